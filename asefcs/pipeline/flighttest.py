"""Stage ``flight_test``: the simulated flight test in the FOM (the paper's Sec. V, Figs. 18-21; :mod:`asefcs.flighttest`).

The compiled library of the ``verify`` stage is flown, checked to be the one ``verify`` tested (its design
hash and the SHA-256 of its file); the stage passes when the amplitude of the fed-back signal is at least
``min_reduction`` times smaller with the FCS and the identified closed-loop damping of the target mode lies
within ``damping_tolerance`` of the ROM's.
"""

from __future__ import annotations

import numpy as np

from ..errors import BuildError
from ..fileio import file_sha256
from .config import Setting
from .fomstages import FOM, rom_from_fom, stage_model
from .mimostages import family, family_prefix, fcs_upstream
from .romstages import load_stage_rom
from .stages import CheckContext, Checked, StageInputs, StageOutput, Upstream, stage


def verified_library(verify: Upstream, design_hash: str):
    """The compiled library the ``verify`` stage tested, checked before the FOM is built: its file's SHA-256 must be the
    one ``verify`` recorded and the design hash it reports the design's (:func:`asefcs.flighttest.flight.open_library`)."""
    from ..flighttest.flight import open_library

    library_path = verify.path("library")
    if file_sha256(library_path) != verify.result["library_sha256"]:
        raise BuildError(f"{library_path}: not the library the verify stage tested (its SHA-256 differs)")
    return open_library(library_path, design_hash)


def _check_flight(context: CheckContext) -> Checked:
    s = dict(context.settings)
    if context.facts.get("rom_source") != FOM:
        raise context.error(
            "rom.source",
            f"the flight test compares the ROM with the FOM it was built from: expected 'fom', got {context.facts.get('rom_source')!r}",
        )
    for name in ("t_end", "ic_amplitude", "oscillation_window", "min_reduction", "damping_tolerance"):
        if not s[name] > 0.0:
            raise context.error(name, f"expected a positive value, got {s[name]}")
    needed = s["oscillation_delay"] + s["oscillation_window"]
    if s["t_end"] < needed:
        raise context.error("t_end", f"expected at least {needed:g} s (oscillation_delay + oscillation_window), got {s['t_end']:g} s")
    prefix = family_prefix(context.stage)
    fom, sample = context.facts["fom"], context.facts.get(f"{prefix}design_sample_time")
    if sample is not None and abs(sample - fom["dt"]) > 0.01 * fom["dt"]:
        raise context.error(
            f"{prefix}design.sample_time",
            f"the FCS runs once per FOM step: expected the FOM's {fom['dt'] * 1e3:.4g} ms (sample_time = 'fom'), got {sample * 1e3:.4g} ms",
        )
    if fom["n_modes"] < context.facts["signals"]["n_modes"]:
        raise context.error(
            "fom.modes", f"the flight test's FOM needs at least the ROM's {context.facts['signals']['n_modes']} modes, got {fom['n_modes']}"
        )
    if s["ic_mode"] is not None and not 1 <= s["ic_mode"] <= context.facts["signals"]["n_modes"]:
        raise context.error("ic_mode", f"expected a mode of the ROM from 1 to {context.facts['signals']['n_modes']}, got {s['ic_mode']}")
    return Checked(s)


@stage(
    "flight_test",
    title="simulated flight test in the FOM with and without the compiled FCS (Sec. V, Figs. 18-21)",
    check=_check_flight,
    requires=("fom", "rom", "design", "verify"),
    reads=("flight",),
    long=True,
    fom=True,
    by_default=rom_from_fom,
    output="fig18-fig21, fig21b, flight.npz; amplitude with and without FCS, identified damping, ROM-FOM correlation, "
    "peak deflection, limit intervals, run times",
    settings=(
        Setting("t_end", "quantity", "10s", "simulated time of each FOM run", dimension="time", quick="6s"),
        Setting(
            "ic_mode",
            "int",
            None,
            "aeroelastic mode whose structural mode shape is the initial deflection (default: the design's target mode)",
        ),
        Setting("ic_amplitude", "quantity", "0.01m", "largest nodal translation of the initial deflection", dimension="length"),
        Setting("oscillation_window", "quantity", "1s", "window of the oscillation amplitude", dimension="time"),
        Setting(
            "oscillation_delay",
            "quantity",
            "5s",
            "time after the FCS takes over (t = 0) at which the amplitudes are compared",
            dimension="time",
        ),
        Setting("min_reduction", "float", 3.0, "required ratio of the amplitudes without and with the FCS"),
        Setting("damping_tolerance", "float", 0.2, "allowed relative difference of the identified closed-loop damping, FOM against ROM"),
    ),
)
def flight_test_stage(inputs: StageInputs) -> StageOutput:
    from ..analysis.modes import open_loop_analysis
    from ..fcs.designfile import load_design
    from ..flighttest.figures import plot_flight_test
    from ..flighttest.flight import TargetMode, fly

    s = inputs.settings
    design = fcs_upstream(inputs, "design").result
    verify = fcs_upstream(inputs, "verify")
    library = verified_library(verify, design["design_hash"])
    model = stage_model(inputs.upstream["fom"].result)
    rom = load_stage_rom(inputs)
    system = rom.at_speed(model.flow.speed, model.flow.rho)
    mode_index = int(design["target_mode"]) if s["ic_mode"] is None else int(s["ic_mode"])
    structural_mode = open_loop_analysis(system).mode(mode_index).structural_name
    fcs = load_design(fcs_upstream(inputs, "design").path("design"), rom=rom)
    flight_settings = {
        "t_end": s["t_end"],
        "ic_amplitude": s["ic_amplitude"],
        "oscillation_window": s["oscillation_window"],
        "oscillation_delay": s["oscillation_delay"],
        "progress": inputs.progress,
    }
    if design.get("kind") == "mimo":
        return _mimo_flight(inputs, model, system, fcs, library, design, mode_index, flight_settings)
    flight = fly(model, system, fcs, library, TargetMode.of_design(design), structural_mode=structural_mode, **flight_settings)
    series = flight.series
    inputs.progress(1, 1, "figures")
    files = plot_flight_test(
        flight.t,
        series,
        inputs.out,
        signal=fcs.sensors[0],
        surfaces=list(fcs.surfaces),
        position_limit=float(np.max(fcs.position_limit)),
        rate_limit=float(np.max(fcs.rate_limit)),
    )
    np.savez(inputs.out / "flight.npz", t=flight.t, surfaces=np.array(fcs.surfaces), **series)
    files["flight"] = "flight.npz"
    numbers = flight.numbers
    reduced, damped = flight.reduction >= s["min_reduction"], flight.damping_error <= s["damping_tolerance"]
    numbers["oscillation"].update({"min_reduction": s["min_reduction"], "met": reduced})
    numbers["damping"].update({"tolerance": s["damping_tolerance"], "met": damped})
    numbers.update({"ic_mode": mode_index, "fcs_library": verify.result["library"], "passed": reduced and damped})
    return StageOutput(numbers, files, passed=reduced and damped)


def _mimo_flight(inputs: StageInputs, model, system, fcs, library, design: dict, ic_mode: int, flight_settings: dict) -> StageOutput:
    """The flight test of a MIMO design: one pair of flights per target mode (:func:`asefcs.flighttest.targets.fly_targets`),
    the first from ``ic_mode``'s shape; passes when the first fed-back signal's amplitude is ``min_reduction`` times
    smaller with the FCS and every target's identified damping FOM against ROM lies within ``damping_tolerance``."""
    from ..analysis.modes import open_loop_analysis
    from ..flighttest.figures import plot_flight_test, plot_mimo_flight
    from ..flighttest.flight import TargetMode
    from ..flighttest.targets import FlightTarget, fly_targets

    s = inputs.settings
    analysis = open_loop_analysis(system)
    by_name = {m.structural_name: m.index for m in analysis.aeroelastic_modes}
    altitude = _flight_altitude(inputs, design)
    first = analysis.mode(ic_mode).structural_name
    names = [first] + [t["structural_mode"] for t in design["target_modes"] if t["structural_mode"] != first]
    targets = [FlightTarget(by_name[n], n, TargetMode.of_mimo_design(design, n, altitude)) for n in names]
    flight = fly_targets(model, system, fcs, library, targets, **flight_settings)
    inputs.progress(1, 1, "figures")
    limits = {"position_limit": float(np.max(fcs.position_limit)), "rate_limit": float(np.max(fcs.rate_limit))}
    files = plot_flight_test(flight.t, flight.series, inputs.out, signal=fcs.sensors[0], surfaces=list(fcs.surfaces), **limits)
    files.update(plot_mimo_flight(flight.t, flight.series, inputs.out, fcs=fcs, signals=list(flight.numbers["fed_back_signals"])))
    np.savez(inputs.out / "flight.npz", t=flight.t, surfaces=np.array(fcs.surfaces), **flight.series)
    files["flight"] = "flight.npz"
    numbers = flight.numbers
    reduced = flight.reduction >= s["min_reduction"]
    damped = all(t["damping"]["fom_closed_vs_rom_closed"] <= s["damping_tolerance"] for t in numbers["targets"])
    numbers["oscillation"].update({"min_reduction": s["min_reduction"], "met": reduced})
    numbers["damping"].update({"tolerance": s["damping_tolerance"], "met": flight.damping_error <= s["damping_tolerance"]})
    for t in numbers["targets"]:
        t["damping"]["met"] = t["damping"]["fom_closed_vs_rom_closed"] <= s["damping_tolerance"]
    verify = fcs_upstream(inputs, "verify")
    numbers.update({"kind": "mimo", "ic_mode": ic_mode, "fcs_library": verify.result["library"], "passed": reduced and damped})
    return StageOutput(numbers, files, passed=reduced and damped)


def _flight_altitude(inputs: StageInputs, design: dict) -> float:
    """The ISA altitude of the run's flight condition, or the first design point's where it has none."""
    from .flight import condition_of

    altitude = condition_of(inputs).altitude
    return float(design["points"][0]["altitude_m"]) if altitude is None else float(altitude)


#: The flight test of the second family of FCS stages (asefcs.pipeline.mimostages).
mimo_flight_test_stage = family(flight_test_stage)
