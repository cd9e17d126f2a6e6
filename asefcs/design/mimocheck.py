r"""The requirements of a MIMO design at every design point, checked exactly (:func:`evaluate`).

At each design point (a ROM at a flight condition, :mod:`asefcs.design.mimo`) with the compensator K:

* **Target damping.** Each target mode reaches its damping ratio. A closed-loop mode is the pole that descends from
  the open-loop mode (:func:`asefcs.design.mimo.closed_loop_modes`); modes are followed from point to point by the
  structural mode they came from (participation factors, :mod:`asefcs.analysis.modes`), so "mode 11" of the first
  point is the same structural motion at every altitude whatever its rank by frequency there.
* **No mode loses damping** beyond the larger of ``loss_tolerance`` (default :data:`LOSS_TOLERANCE` = 5e-5 in ζ)
  and ``relative_loss`` (default :data:`RELATIVE_LOSS` = 1 %) of the mode's own open-loop damping. The absolute
  part is a loss no four-digit damping table shows (half a unit in its last digit), 1/300 of the ζ = 0.015
  (g = 0.03) that MIL-A-8870C asks of every mode, and above the round-off of a ROM's near-degenerate
  symmetric/antisymmetric pairs (up to 2e-5 on the fighter ROM); the former 1e-6 failed designs that left every
  damping unchanged to four digits (a paper-like 60-state ROM's worst loss was 6.6e-6). The relative part: a
  mode whose damping drops by 1 % decays 1 % slower, a tenth of what a flight test resolves (damping identified
  from flight or FOM responses to ±10-20 %; the flight test here compares FOM and ROM to 20 %).
* **Classical margins loop at a time** at every actuator input with the other loops closed (MIL-F-9490D,
  6 dB and 45° for the flexible modes): the loop is broken at surface i of the n_s surfaces the mixes move,
  L_s = T K P_s, and with S = (I + L_s)⁻¹ the loop seen there is L_i = 1/S_ii − 1 (the other loops closed);
  its margins are those of :func:`asefcs.design.loop.loop_margins` (every crossover, located by root finding).
* **Multi-loop disk margin** at the plant input, every surface perturbed at once and independently
  (Seiler, Packard & Gahinet, "An introduction to disk margins", IEEE Control Systems Magazine 2020): the
  balanced (skew 0) disk margin α = 1 / max_ω μ(S − I/2), μ over diagonal complex perturbations, by
  python-control's ``disk_margins`` (slycot's AB13MD upper bound). α ≥ 0.45 is a disk of ±3.98 dB and ±25.4°
  (:data:`DISK_MARGIN`); reported with the frequency where it is least.
* **Stability** of the closed loop (every eigenvalue in the open left half-plane).
* **Signals used.** Every input mix excites and every output sees one of the target modes (residue above
  1e-6 of the largest residue of any aeroelastic mode): a mix or a signal the loop cannot use is a request the plant cannot meet.

Frequency grids are those of :meth:`~asefcs.design.mimo.MimoPlant.frequency_grid`, refined about every lightly
damped pole of the plant, of the compensator and of the closed loop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np

from ..analysis.modes import damping_ratio
from ..errors import ConfigError
from .loop import GAIN_MARGIN_DB, PHASE_MARGIN_DEG, Margins, check_loss_tolerance, loop_margins
from .mimo import MimoPlant, closed_loop, closed_loop_modes, modal_form, modal_response

#: Default tolerance on a loss of damping ratio, absolute and relative to the mode's own damping (module docstring).
LOSS_TOLERANCE = 5e-5
RELATIVE_LOSS = 0.01
#: Required balanced disk margin α at the plant input: ±3.98 dB, ±25.4° (module docstring).
DISK_MARGIN = 0.45
#: A residue below this fraction of the largest: the signal does not reach the target modes.
UNUSED_RESIDUE = 1e-6


@dataclass(frozen=True)
class MimoRequirements:
    """What every design point must meet: ``targets`` (structural mode name, damping ratio) and the limits of the
    module docstring."""

    targets: tuple[tuple[str, float], ...]
    loss_tolerance: float = LOSS_TOLERANCE
    relative_loss: float = RELATIVE_LOSS
    gain_margin_db: float = GAIN_MARGIN_DB
    phase_margin_deg: float = PHASE_MARGIN_DEG
    disk_margin: float = DISK_MARGIN

    def __post_init__(self) -> None:
        if not self.targets:
            raise ConfigError("expected at least one target mode", field="mode")
        for name, zeta in self.targets:
            if not (isinstance(zeta, (int, float)) and 0.0 < zeta < 1.0):
                raise ConfigError(f"expected a damping ratio between 0 and 1 for {name}, got {zeta!r}", field="damping")
        check_loss_tolerance(self.loss_tolerance)
        if not (isinstance(self.relative_loss, (int, float)) and 0.0 <= self.relative_loss < 1.0):
            raise ConfigError(f"expected a fraction from 0 to 1, got {self.relative_loss!r}", field="relative_loss")
        if not (math.isfinite(self.disk_margin) and 0.0 < self.disk_margin < 2.0):
            raise ConfigError(f"expected a disk margin alpha between 0 and 2, got {self.disk_margin!r}", field="disk_margin")

    @property
    def target_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.targets)

    def allowed_loss(self, damping_open: float) -> float:
        """The loss of damping ratio a mode of open-loop damping ``damping_open`` may have (module docstring)."""
        return max(self.loss_tolerance, self.relative_loss * abs(damping_open))


@dataclass(frozen=True)
class DiskMargin:
    """Balanced disk margin α, the gain (±dB) and phase (±deg) it allows, at ``frequency_rad_s``."""

    alpha: float
    gain_margin_db: float
    phase_margin_deg: float
    frequency_rad_s: float

    @classmethod
    def of_alpha(cls, alpha: float, frequency_rad_s: float) -> DiskMargin:
        """The skew-0 disk of radius α: gains (1 ∓ α/2)/(1 ± α/2), phase 2 atan(α/2)."""
        if alpha >= 2.0:
            return cls(alpha, math.inf, 90.0, frequency_rad_s)
        gain = 20.0 * math.log10((1.0 + 0.5 * alpha) / (1.0 - 0.5 * alpha))
        return cls(alpha, gain, math.degrees(2.0 * math.atan(0.5 * alpha)), frequency_rad_s)


@dataclass(frozen=True, eq=False)
class PointReport:
    """What the compensator does at one design point (module docstring)."""

    plant: MimoPlant
    compensator: control.StateSpace
    closed: control.StateSpace
    eigenvalues: np.ndarray  # of the closed loop
    modes_closed: tuple[complex, ...]  # per aeroelastic mode of plant.open_loop, in its order (mimo.closed_loop_modes)
    loop_margins: tuple[Margins, ...]  # per surface of plant.surfaces
    disk: DiskMargin
    stable: bool
    requirements: dict = field(default_factory=dict)

    @property
    def met(self) -> bool:
        return bool(self.requirements.get("met", False))

    def damping_closed(self, structural_name: str) -> float:
        mode = self.plant.mode_by_structure(structural_name)
        return damping_ratio(self.modes_closed[mode.index - 1])

    def to_json(self) -> dict:
        c = self.plant.condition
        targets = dict(self.requirements.get("targets", {}))
        return {
            "altitude_m": c.altitude,
            "pressure_pa": c.pressure,
            "density_kg_m3": c.density,
            "mach": self.plant.system.rom.mach,
            "rom": self.plant.system.rom.source,
            "modes": [
                {
                    "mode": m.index,
                    "structural_mode": m.structural_name,
                    "freq_hz_open": m.freq_hz,
                    "damping_open": m.damping,
                    "freq_hz_closed": abs(lam.imag) / (2.0 * math.pi),
                    "damping_closed": damping_ratio(lam),
                    "damping_target": targets.get(m.structural_name, {}).get("damping_target"),
                }
                for m, lam in zip(self.plant.open_loop.aeroelastic_modes, self.modes_closed)
            ],
            "loop_margins": [
                {
                    "surface": surface,
                    "gain_margin_db": m.gain_margin_db,
                    "phase_margin_deg": m.phase_margin_deg,
                    "phase_crossovers_hz": [w / (2.0 * math.pi) for w in m.phase_crossovers_rad_s],
                    "gain_crossovers_hz": [w / (2.0 * math.pi) for w in m.gain_crossovers_rad_s],
                    "stability_margin": m.stability_margin,
                }
                for surface, m in zip(self.plant.surfaces, self.loop_margins)
            ],
            "disk_margin": {
                "alpha": self.disk.alpha,
                "gain_margin_db": self.disk.gain_margin_db,
                "phase_margin_deg": self.disk.phase_margin_deg,
                "frequency_hz": self.disk.frequency_rad_s / (2.0 * math.pi),
            },
            "closed_loop_stable": self.stable,
            "requirements": self.requirements,
        }


@dataclass(frozen=True, eq=False)
class MimoReport:
    """The :class:`PointReport` of every design point and the worst case over them."""

    points: tuple[PointReport, ...]
    requirements: MimoRequirements

    @property
    def met(self) -> bool:
        return all(p.met for p in self.points)

    def shortfall(self) -> float:
        """The largest relative shortfall of any requirement at any point: (required − reached)/required for each
        target's damping, each margin and the disk margin, (loss − allowed)/allowed for each loss of damping; ≤ 0 when
        every requirement is met, infinite for an unstable closed loop or an unused signal."""
        r, worst = self.requirements, -math.inf
        for p in self.points:
            req = p.requirements
            if not (req["closed_loop_stable"] and req["signals_used"]):
                return math.inf
            parts = [(t["damping_target"] - t["damping_closed"]) / t["damping_target"] for t in req["targets"].values()]
            parts.append((req["worst_loss"] - req["worst_loss_allowed"]) / req["worst_loss_allowed"])
            parts += [(r.gain_margin_db - m.gain_margin_db) / r.gain_margin_db for m in p.loop_margins if m.gain_margin_db is not None]
            parts += [
                (r.phase_margin_deg - m.phase_margin_deg) / r.phase_margin_deg for m in p.loop_margins if m.phase_margin_deg is not None
            ]
            parts.append((r.disk_margin - p.disk.alpha) / r.disk_margin)
            worst = max(worst, *parts)
        return worst

    def worst(self) -> dict:
        """The least damping of each target, least margins and disk margin over the points, the largest loss."""
        gms = [m.gain_margin_db for p in self.points for m in p.loop_margins if m.gain_margin_db is not None]
        pms = [m.phase_margin_deg for p in self.points for m in p.loop_margins if m.phase_margin_deg is not None]
        disk = min(self.points, key=lambda p: p.disk.alpha)
        return {
            "target_damping": {name: min(p.damping_closed(name) for p in self.points) for name in self.requirements.target_names},
            "largest_loss": max(p.requirements["largest_loss"] for p in self.points),
            "gain_margin_db": min(gms) if gms else None,
            "phase_margin_deg": min(pms) if pms else None,
            "disk_margin_alpha": disk.disk.alpha,
            "disk_margin_frequency_hz": disk.disk.frequency_rad_s / (2.0 * math.pi),
            "disk_margin_altitude_m": disk.plant.condition.altitude,
        }

    def to_json(self) -> dict:
        r = self.requirements
        return {
            "met": self.met,
            "requirements": {
                "targets": {name: zeta for name, zeta in r.targets},
                "loss_tolerance": r.loss_tolerance,
                "relative_loss": r.relative_loss,
                "gain_margin_db": r.gain_margin_db,
                "phase_margin_deg": r.phase_margin_deg,
                "disk_margin_alpha": r.disk_margin,
                "disk_margin_gain_db": DiskMargin.of_alpha(r.disk_margin, 0.0).gain_margin_db,
                "disk_margin_phase_deg": DiskMargin.of_alpha(r.disk_margin, 0.0).phase_margin_deg,
            },
            "worst": self.worst(),
            "points": [p.to_json() for p in self.points],
        }


def surface_loop(plant: MimoPlant, compensator: control.StateSpace | tuple, omega: np.ndarray) -> np.ndarray:
    """L_s(jω) = T K(jω) P_s(jω) (n_ω x n_s x n_s), the loop broken at the actuator inputs; ``compensator`` a state
    space or its :func:`~asefcs.design.mimo.modal_form`."""
    form = compensator if isinstance(compensator, tuple) else modal_form(compensator.A, compensator.B, compensator.C, compensator.D)
    return plant.allocation @ modal_response(form, omega) @ plant.surface_response(omega)


def loop_at_a_time(L_s: np.ndarray) -> np.ndarray:
    """L_i = 1/S_ii − 1 for every surface i (n_ω x n_s): the loop at surface i with the other loops closed."""
    S = np.linalg.inv(np.eye(L_s.shape[-1])[None] + L_s)
    return 1.0 / np.diagonal(S, axis1=1, axis2=2) - 1.0


def target_residues(plant: MimoPlant, names: Sequence[str]) -> np.ndarray:
    """|v_j| |w_j| per target and signal: (n_targets, n_y, n_u) magnitudes of the residues C x_j y_j B (Eq. 16) of the
    loop plant at each target mode."""
    lam, X, Y, _ = plant.loop_modes()
    out = []
    for name in names:
        j = int(np.argmin(np.abs(lam - plant.mode_by_structure(name).eigenvalue)))
        out.append(np.abs(np.outer(np.asarray(plant.plant.C) @ X[:, j], Y[j] @ np.asarray(plant.plant.B))))
    return np.array(out)


def largest_residue(plant: MimoPlant) -> float:
    """The largest residue magnitude of :func:`target_residues` over every aeroelastic mode of ``plant``: the scale of
    :data:`UNUSED_RESIDUE`."""
    return float(np.max(target_residues(plant, [m.structural_name for m in plant.open_loop.aeroelastic_modes])))


def reachable(plant: MimoPlant, names: Sequence[str]) -> list[bool]:
    """Per target: does some input excite it and some output see it (residue above :data:`UNUSED_RESIDUE` of
    :func:`largest_residue`)?"""
    scale = largest_residue(plant)
    return [bool(np.max(r) > UNUSED_RESIDUE * scale) for r in target_residues(plant, names)]


def evaluate_point(plant: MimoPlant, compensator: control.StateSpace, requirements: MimoRequirements) -> PointReport:
    """Every requirement of the module docstring at one design point."""
    k = compensator
    closed = closed_loop(plant, k)
    eigenvalues, modes = closed_loop_modes(plant, np.asarray(closed.A, dtype=float))
    modes_closed = tuple(complex(x) for x in modes)
    stable = bool(np.all(eigenvalues.real < 0.0))
    k_poles = np.linalg.eigvals(np.asarray(k.A)) if k.nstates else np.zeros(0)
    grid = plant.frequency_grid(np.concatenate([k_poles, eigenvalues]))
    k_form = modal_form(k.A, k.B, k.C, k.D)
    L_i = loop_at_a_time(surface_loop(plant, k_form, grid))

    def exact(i: int):
        return lambda w: complex(loop_at_a_time(surface_loop(plant, k_form, np.array([w])))[0, i])

    margins = tuple(loop_margins(grid, L_i[:, i], exact(i)) for i in range(len(plant.surfaces)))
    disk = disk_margin(plant, k, grid) if stable else DiskMargin(0.0, 0.0, 0.0, math.nan)
    report = PointReport(plant, k, closed, eigenvalues, modes_closed, margins, disk, stable)
    return PointReport(**{**report.__dict__, "requirements": _requirements(report, requirements)})


def disk_margin(plant: MimoPlant, compensator: control.StateSpace, grid: np.ndarray) -> DiskMargin:
    """The balanced disk margin at the plant input (module docstring), by python-control's ``disk_margins``."""
    loop = control.series(plant.surface_plant(), compensator, control.ss([], [], [], plant.allocation))
    alpha, _, _ = control.disk_margins(loop, grid, skew=0.0, returnall=True)
    worst = int(np.argmin(alpha))
    return DiskMargin.of_alpha(float(alpha[worst]), float(grid[worst]))


def _requirements(report: PointReport, r: MimoRequirements) -> dict:
    plant = report.plant
    names = r.target_names
    targets = {
        name: {
            "mode": plant.mode_by_structure(name).index,
            "damping_target": zeta,
            "damping_open": plant.mode_by_structure(name).damping,
            "damping_closed": report.damping_closed(name),
            "met": report.damping_closed(name) >= zeta,
        }
        for name, zeta in r.targets
    }
    losses = {
        m.index: (m.damping - damping_ratio(lam), r.allowed_loss(m.damping))
        for m, lam in zip(plant.open_loop.aeroelastic_modes, report.modes_closed)
        if m.structural_name not in names
    }
    worst = max(losses, key=lambda i: losses[i][0] - losses[i][1]) if losses else None
    residues = target_residues(plant, names)
    scale = largest_residue(plant)
    unused_out = [y for i, y in enumerate(plant.outputs) if not np.max(residues[:, i, :]) > UNUSED_RESIDUE * scale]
    unused_in = [u for j, u in enumerate(plant.inputs) if not np.max(residues[:, :, j]) > UNUSED_RESIDUE * scale]
    gms = [m.gain_margin_db for m in report.loop_margins if m.gain_margin_db is not None]
    pms = [m.phase_margin_deg for m in report.loop_margins if m.phase_margin_deg is not None]
    req = {
        "targets": targets,
        "largest_loss": max((loss for loss, _ in losses.values()), default=0.0),
        "worst_loss_mode": worst,
        "worst_loss": losses[worst][0] if worst else 0.0,
        "worst_loss_allowed": losses[worst][1] if worst else r.loss_tolerance,
        "unused_inputs": unused_in,
        "unused_outputs": unused_out,
        "targets_met": all(t["met"] for t in targets.values()),
        "no_mode_loses_damping": all(loss <= allowed for loss, allowed in losses.values()),
        "gain_margin_met": all(g >= r.gain_margin_db for g in gms),
        "phase_margin_met": all(p >= r.phase_margin_deg for p in pms),
        "disk_margin_met": report.disk.alpha >= r.disk_margin,
        "closed_loop_stable": report.stable,
        "signals_used": not unused_in and not unused_out,
    }
    req["met"] = all(v for v in req.values() if isinstance(v, bool))
    return req


def evaluate(plants: Sequence[MimoPlant], compensator: control.StateSpace, requirements: MimoRequirements) -> MimoReport:
    """The requirements at every design point of ``plants`` (module docstring)."""
    return MimoReport(tuple(evaluate_point(p, compensator, requirements) for p in plants), requirements)
