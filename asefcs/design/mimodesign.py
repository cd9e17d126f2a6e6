r"""The MIMO design workflow: several input mixes, several fed-back signals, several target modes, one
fixed-order compensator for several flight conditions at once.

From a :class:`MimoRequest` on a ROM: the loop plant at every design altitude (:func:`~.mimo.mimo_plant`,
the sampled loop's delay of 1.5 sample times, :func:`~.loop.sampled_delay`), the seed of modal channels from
first-order eigenvalue perturbation (:func:`~.structured.seed_channels`, Eq. 14-16 applied to the loop plant),
the multi-model tuning (:func:`~.mimotune.tune`), the requirements checked exactly at every point
(:func:`~.mimocheck.evaluate`), and the FCS of the design file around the compensator
(:meth:`asefcs.fcs.model.Fcs.mimo`, Tustin prewarped at the first target mode). :class:`MimoOutcome` holds the
numbers and writes the design file. Method and its justification: docs/mimo.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import control
from threadpoolctl import threadpool_limits

from ..errors import ConfigError
from ..fcs.designfile import save_design
from ..fcs.model import DEFAULT_POSITION_LIMIT, DEFAULT_RATE_LIMIT, Fcs
from ..fileio import jsonable
from ..rom.model import Rom, control_labels
from . import mimotune, structured
from .loop import DEFAULT_ALTITUDE_M, sampled_delay
from .mimo import MimoPlant, mimo_plant
from .mimocheck import LOSS_TOLERANCE, MimoReport, MimoRequirements, evaluate, reachable

#: The seed moves each target this share of the way to its damping (the first stage of :data:`mimotune.STAGES`).
SEED_SHARE = 0.25
#: Damping of the seed's band-pass sections, and the share of a section's phase taken by its detuning.
SEED_ZETA_B = 0.15
SEED_DETUNE_SHARE = 0.5


@dataclass(frozen=True)
class MimoRequest:
    """What the engineer asks of a MIMO design (units SI: m, s, rad, rad/s).

    ``targets``: (aeroelastic mode number at the first altitude, damping ratio) pairs; ``altitudes``: the design
    points (ISA at the ROM's Mach number); ``order``: the compensator's states in all (None: 5 per target, at most 10).
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    targets: tuple[tuple[int, float], ...]
    altitudes: tuple[float, ...] = (DEFAULT_ALTITUDE_M,)
    order: int | None = None
    actuator: str = "seventh_order"
    hinge_stiffness: float | None = None
    sample_time: float = 1e-3
    engage_time: float | None = 15.0
    rate_limit: float = DEFAULT_RATE_LIMIT
    position_limit: float = DEFAULT_POSITION_LIMIT
    discretisation: str = "tustin"
    loss_tolerance: float = LOSS_TOLERANCE
    iterations: int = mimotune.ITERATIONS


@dataclass(frozen=True, eq=False)
class MimoOutcome:
    """The designed loop: the plants, the report over every design point, the compensator, the FCS, the numbers."""

    plants: tuple[MimoPlant, ...]
    report: MimoReport
    compensator: control.StateSpace
    fcs: Fcs
    numbers: dict

    @property
    def met(self) -> bool:
        return self.report.met

    def save(self, design_path: str | Path) -> Path:
        """Write the design file with the worst case over the design points as its notes."""
        notes = {k: v for k, v in self.numbers.items() if k != "points"}
        return save_design(self.fcs, design_path, notes=jsonable(notes))


def plants_of(rom: Rom, request: MimoRequest) -> tuple[MimoPlant, ...]:
    """The loop plant of ``request`` at every design altitude."""
    if not request.altitudes:
        raise ConfigError("expected at least one design altitude", field="altitudes")
    return tuple(
        mimo_plant(
            rom.at_altitude(altitude),
            inputs=request.inputs,
            outputs=request.outputs,
            actuator=request.actuator,
            hinge_stiffness=request.hinge_stiffness,
            delay=sampled_delay(request.sample_time),
        )
        for altitude in request.altitudes
    )


def requirements_of(plant: MimoPlant, request: MimoRequest) -> MimoRequirements:
    """The requirements of ``request`` with its target mode numbers named by their structural modes (which a
    mode keeps from one flight condition to the next while its number by frequency may change)."""
    modes = plant.open_loop.aeroelastic_modes
    targets = []
    for number, zeta in request.targets:
        if not 1 <= int(number) <= len(modes):
            raise ConfigError(f"expected an aeroelastic mode number from 1 to {len(modes)}, got {number}", field="target")
        targets.append((modes[int(number) - 1].structural_name, float(zeta)))
    names = [name for name, _ in targets]
    if len(set(names)) < len(names):
        raise ConfigError(f"a target mode is given twice: {[n for n, _ in request.targets]}", field="target")
    return MimoRequirements(targets=tuple(targets), loss_tolerance=request.loss_tolerance)


def seed(plant: MimoPlant, requirements: MimoRequirements, order: int | None) -> tuple[structured.ModalChannels, list[float]]:
    """The seed compensator (:func:`~.structured.seed_channels`): channel j moves target j :data:`SEED_SHARE` of the
    way to its damping, Δλ_j = −Δζ_j |λ_j|; a target no input reaches or no output sees
    (:func:`~.mimocheck.reachable`) gets a zero channel. Returns the channels and |Im λ_j| of the targets' eigenvalues
    of the loop plant (the sections' reference frequencies ω_t)."""
    n_targets = len(requirements.targets)
    order = structured.default_order(n_targets) if order is None else int(order)
    if order < 2 * n_targets:
        raise ConfigError(f"expected an order of at least 2 per target mode ({2 * n_targets}), got {order}", field="order")
    modes = [plant.mode_by_structure(name) for name in requirements.target_names]
    directions = [
        d if ok else structured.TargetDirections(d.eigenvalue, 0.0 * d.output_direction, 0.0 * d.input_direction)
        for d, ok in zip(
            structured.target_directions(plant.plant, [m.eigenvalue for m in modes]), reachable(plant, requirements.target_names)
        )
    ]
    shifts = [SEED_SHARE * (zeta - m.damping) * abs(m.eigenvalue) for m, (_, zeta) in zip(modes, requirements.targets)]
    channels = structured.seed_channels(directions, shifts, structured.channel_orders(order, n_targets), SEED_ZETA_B, SEED_DETUNE_SHARE)
    return channels, [abs(d.eigenvalue.imag) for d in directions]


def design_mimo(rom: Rom, request: MimoRequest) -> MimoOutcome:
    """The MIMO design of ``request`` on ``rom`` (module docstring); with no target any input reaches, the zero
    compensator is evaluated (nothing to tune) and the report says so. Of the tuning's candidates
    (:func:`~.mimotune.tune`) the last that meets every requirement is taken, else the one of least
    :meth:`~.mimocheck.MimoReport.shortfall`. BLAS runs on one thread: its matrices (about 110 states) are too small to
    gain from more, and on a loaded machine extra threads cost several times the work in waiting."""
    with threadpool_limits(limits=1, user_api="blas"):
        return _design_mimo(rom, request)


def _design_mimo(rom: Rom, request: MimoRequest) -> MimoOutcome:
    start_wall, start_cpu = time.perf_counter(), time.process_time()
    plants = plants_of(rom, request)
    requirements = requirements_of(plants[0], request)
    channels, omegas = seed(plants[0], requirements, request.order)
    layout = structured.Layout.for_seed(channels, omegas)
    problem = mimotune.Problem(plants, requirements, layout)
    candidates = [layout.to_vector(channels)]
    if any(reachable(plants[0], requirements.target_names)):
        candidates = mimotune.tune(problem, candidates[0], iterations=request.iterations)
    best = None
    for x in reversed(candidates):
        compensator = layout.channels(x).state_space(
            inputs=control_labels(plants[0].output_labels), outputs=control_labels(plants[0].inputs)
        )
        report = evaluate(plants, compensator, requirements)
        if best is None or report.shortfall() < best[2].shortfall():
            best = (x, compensator, report)
        if report.met:
            break
    x, compensator, report = best
    seconds = (time.perf_counter() - start_wall, time.process_time() - start_cpu)
    plant = plants[0]
    dt = request.sample_time
    prewarp = omegas[0] if request.discretisation == "tustin" and omegas[0] < math.pi / dt else None
    fcs = Fcs.mimo(
        rom,
        inputs=plant.inputs,
        outputs=plant.outputs,
        compensator=compensator,
        actuator=plant.actuator,
        rate_limit=request.rate_limit,
        position_limit=request.position_limit,
        engage_time=request.engage_time,
        dt=dt,
        discretisation=request.discretisation,
        prewarp_rad_s=prewarp,
        hinge_stiffness=[float(k) for k in plant.hinge_stiffness],
    )
    numbers = report.to_json()
    numbers.update(
        {
            "inputs": list(plant.inputs),
            "outputs": list(plant.outputs),
            "surfaces": list(plant.surfaces),
            "order": layout.channels(x).order,
            "channels": layout.channels(x).to_json(plant.output_labels, plant.inputs),
            "design_wall_s": seconds[0],
            "design_cpu_s": seconds[1],
            "optimiser_evaluations": problem.evaluations,
            "sample_time_s": dt,
            "delay_s": plant.delay,
            "engage_time_s": request.engage_time,
            "rate_limit_deg_s": math.degrees(request.rate_limit),
            "position_limit_deg": math.degrees(request.position_limit),
            "discretisation": request.discretisation,
            "design_hash": fcs.discretise().design_hash,
        }
    )
    return MimoOutcome(plants, report, compensator, fcs, jsonable(numbers))


def parse_targets(specs: Sequence[str], field: str = "target") -> tuple[tuple[int, float], ...]:
    """``["11:0.03", "8:0.01"]`` → ((11, 0.03), (8, 0.01)): mode number and damping ratio."""
    out = []
    for spec in specs:
        number, sep, zeta = str(spec).partition(":")
        try:
            out.append((int(number), float(zeta)))
        except ValueError:
            raise ConfigError(f"expected MODE:DAMPING such as 11:0.03, got {spec!r}", field=field) from None
        if not sep:
            raise ConfigError(f"expected MODE:DAMPING such as 11:0.03, got {spec!r}", field=field)
    return tuple(out)
