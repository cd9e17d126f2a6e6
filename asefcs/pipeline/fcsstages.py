"""Stages of the FCS: ``design`` (section IV.B), ``survey`` (Figs. 6-12), ``simulate`` (Figs. 13-15), ``verify`` (V.A).

* ``design``: the SISO loop plant (:func:`asefcs.design.loop.siso_plant`, differential aileron to nose lateral
  acceleration by default, Eq. 17), the automatic compensator (:func:`asefcs.design.automatic.design_compensator`)
  or the user's (``compensator = FILE``, evaluated), and the design file (:func:`asefcs.fcs.model.Fcs.siso`,
  :func:`asefcs.fcs.designfile.save_design`); passes when every requirement is met (target damping, no mode
  loses damping beyond ``loss_tolerance``, 6 dB / 45 deg margins, stable closed loop). ``sample_time =
  "fom"`` takes the FOM's time step (the FCS of the flight test runs once per FOM step).
  ``kind = "mimo"``: a MIMO design instead (:mod:`.mimostages`, docs/mimo.md).
* ``survey``: root loci, initial-condition response, input sensitivity, Bode plots (:mod:`asefcs.design.survey`).
* ``simulate``: the sampled-data closed loop of the ROM with rate limit and saturation, engaged at the
  design's engage time (:func:`asefcs.sim.fast.simulate`); the oscillation amplitude of the fed-back
  signal before engage and ``oscillation_delay`` after it (:func:`oscillation_amplitude`).
* ``verify``: generate the FCS as Rust source, compile it, load it, and compare it open and closed loop
  with the Python reference and the kernel (:func:`asefcs.codegen.build.build`, :func:`asefcs.codegen.verify.verify`);
  passes at 1e-12 relative. Its output holds the compiled library and the generated crate.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..codegen.verify import RTOL
from ..design.loop import DAMPING_TOLERANCE
from ..errors import UserError
from ..fileio import file_sha256
from ..inputs import unknown_name
from .config import Setting
from .flight import condition_of
from .mimostages import check_mimo_design, design_settings, family, family_prefix, fcs_upstream, run_mimo_design, run_mimo_survey
from .romstages import analysis_of, load_stage_rom, signals_of
from .stages import CheckContext, Checked, StageInputs, StageOutput, stage

DEFAULT_INPUT = "ail_left-ail_right"
DEFAULT_OUTPUT = "nose.ay"
#: ``sample_time`` keyword: the full-order model's time step (the FCS runs once per FOM step, Sec. V).
FOM_STEP = "fom"


# -- design ----------------------------------------------------------------------------------------
def _check_design(context: CheckContext) -> Checked:
    from ..design.automatic import MAX_ORDER
    from ..design.compensator import load_compensator
    from ..fcs.mixer import mixer

    s = dict(context.settings)
    if s["sample_time"] == FOM_STEP:
        fom = context.facts.get("fom")
        if fom is None:
            raise context.error(
                "sample_time", "'fom' (the FOM's time step) needs the fom stage: set rom.source = 'fom' or list it in pipeline.stages"
            )
        s["sample_time"] = fom["dt"]
    if not s["loss_tolerance"] >= 0.0:
        raise context.error("loss_tolerance", f"expected a non-negative damping ratio, got {s['loss_tolerance']}")
    for name in ("sample_time", "rate_limit", "position_limit"):
        if not s[name] > 0.0:
            raise context.error(name, f"expected a positive value, got {s[name]}")
    if s["engage_time"] < 0.0:
        raise context.error("engage_time", f"expected a non-negative time, got {s['engage_time']} s")
    if s["hinge_stiffness"] is not None and not s["hinge_stiffness"] > 0.0:
        raise context.error("hinge_stiffness", f"expected a positive stiffness in N m/rad, got {s['hinge_stiffness']}")
    prefix = family_prefix(context.stage)
    if s["kind"] == "mimo":
        s = check_mimo_design(context, s, signals_of(context))
        context.facts[f"{prefix}design_mode"] = s["mode"]
        context.facts[f"{prefix}design_sample_time"] = s["sample_time"]
        context.facts[f"{prefix}engage_time"] = s["engage_time"]
        return Checked(s)
    explicit = context.config.explicit.get(context.stage, frozenset())
    for name in ("inputs", "outputs", "targets", "altitudes"):
        if name in explicit:
            raise context.error(name, "a MIMO setting: give kind = 'mimo', or input and output for a SISO design")
    if s["restarts"] < 0:
        raise context.error("restarts", f"expected a non-negative count, got {s['restarts']}")
    if not 2 <= s["order"] <= MAX_ORDER:
        raise context.error("order", f"expected a compensator order from 2 to {MAX_ORDER}, got {s['order']}")
    if not 0.0 < s["damping"] < 1.0:
        raise context.error("damping", f"expected a damping ratio between 0 and 1, got {s['damping']}")
    digest = None
    if s["compensator"] is not None:
        load_compensator(s["compensator"])
        digest = hashlib.sha256(Path(s["compensator"]).read_bytes()).hexdigest()
    signals = signals_of(context)
    if signals is not None:
        try:
            mix = mixer(s["input"], signals["input_names"], field="input", kind="surface")
        except UserError as error:
            raise context.error("input", error.reason) from None
        if mix.rows.shape[0] != 1:
            raise context.error("input", f"expected one input mix for a SISO design, got {s['input']!r}")
        if s["output"] not in signals["output_names"]:
            raise context.error("output", f"{unknown_name('signal', s['output'], signals['output_names'])} (not a signal of the ROM)")
        if s["hinge_stiffness"] is None and not signals["hinge_stiffness"]:
            raise context.error("hinge_stiffness", "the ROM has no hinge_stiffness: give the surfaces' torsional stiffness in N m/rad")
        # Without the ROM itself (built from the FOM when the stages run) the least-damped mode is found then.
        n_aero = len(analysis_of(context).aeroelastic_modes) if "rom" in context.facts.values else signals["n_modes"]
        if s["mode"] is None and "rom" in context.facts.values:
            s["mode"] = analysis_of(context).least_damped().index
        elif s["mode"] is not None and not 1 <= s["mode"] <= n_aero:
            raise context.error("mode", f"expected an aeroelastic mode number from 1 to {n_aero}, got {s['mode']}")
    context.facts[f"{prefix}design_mode"] = s["mode"]
    context.facts[f"{prefix}design_sample_time"] = s["sample_time"]
    context.facts[f"{prefix}engage_time"] = s["engage_time"]
    return Checked(s, digest=digest)


@stage(
    "design",
    title="FCS design: SISO oscillation-reduction compensator",
    check=_check_design,
    requires=("rom",),
    reads=("flight",),
    long=True,
    output="design.json (the design file), compensator.json, damping open and closed loop, margins, requirements",
    settings=(
        *design_settings(),
        Setting("input", "str", DEFAULT_INPUT, "input mix, e.g. 'ail_left-ail_right' (the differential surface of Eq. 17)"),
        Setting("output", "str", DEFAULT_OUTPUT, "fed-back IMU signal of the ROM, e.g. 'nose.ay'"),
        Setting("mode", "int", None, "aeroelastic mode to damp (default: the least-damped one)"),
        Setting("order", "int", 5, "compensator order of the automatic design"),
        Setting("damping", "float", 0.05, "target damping ratio of the mode"),
        Setting(
            "actuator",
            "choice",
            "seventh_order",
            "actuator model on every surface",
            choices=("first_order", "second_order", "seventh_order"),
        ),
        Setting("seed", "int", 0, "seed of the optimiser's random starts"),
        Setting(
            "restarts",
            "int",
            4,
            "further seeded starts of the optimiser while no candidate meets every requirement "
            "(asefcs.design; each costs as much as a start)",
            quick=0,
        ),
        Setting("compensator", "path", None, "your compensator (JSON num/den or A/B/C/D) to evaluate instead of the automatic design"),
        Setting("hinge_stiffness", "float", None, "surface hinge stiffness in N m/rad (default: the ROM's)"),
        Setting(
            "sample_time",
            "quantity",
            "1ms",
            "FCS sample time, or 'fom': the full-order model's time step; the design allows "
            "for the sampled loop's delay of 1.5 sample times",
            dimension="time",
            keywords=(FOM_STEP,),
        ),
        Setting("engage_time", "quantity", "15s", "time the FCS is engaged in the simulations", dimension="time"),
        Setting("rate_limit", "quantity", "100deg/s", "surface rate limit", dimension="angular_rate"),
        Setting("position_limit", "quantity", "25deg", "surface position limit", dimension="angle"),
        Setting("discretisation", "choice", "tustin", "Tustin prewarped at the target mode, or ZOH", choices=("tustin", "zoh")),
        Setting(
            "loss_tolerance",
            "float",
            DAMPING_TOLERANCE,
            "a loss of damping ratio up to this counts as none in the requirement that no other mode loses damping",
        ),
    ),
)
def design_stage(inputs: StageInputs) -> StageOutput:
    from ..design.workflow import DesignRequest, design
    from ..fcs.figures import plot_block_diagrams

    s = inputs.settings
    rom = load_stage_rom(inputs)
    if s["kind"] == "mimo":
        return run_mimo_design(inputs, rom)
    request = DesignRequest(
        input_mix=s["input"],
        output=s["output"],
        mode=s["mode"],
        order=s["order"],
        damping=s["damping"],
        actuator=s["actuator"],
        seed=s["seed"],
        restarts=s["restarts"],
        compensator=s["compensator"],
        hinge_stiffness=s["hinge_stiffness"],
        sample_time=s["sample_time"],
        engage_time=s["engage_time"],
        rate_limit=s["rate_limit"],
        position_limit=s["position_limit"],
        discretisation=s["discretisation"],
        loss_tolerance=s["loss_tolerance"],
    )
    outcome = design(rom, rom.dimensionalise(condition_of(inputs)), request, progress=inputs.progress)
    outcome.save(inputs.out / "design.json", inputs.out / "compensator.json")
    inputs.progress(1, 1, "figures")
    figures = plot_block_diagrams(outcome.fcs, inputs.out, plant=f"{s['input']} → {s['output']}")
    files = {"design": "design.json", "compensator": "compensator.json", **figures}
    return StageOutput(outcome.numbers, files, passed=outcome.met)


def loop_of(inputs: StageInputs):
    """The loop plant of the upstream design, rebuilt from the stored ROM and the design's numbers."""
    from ..design.workflow import loop_of_design

    rom = load_stage_rom(inputs)
    return rom, loop_of_design(rom.dimensionalise(condition_of(inputs)), fcs_upstream(inputs, "design").result)


# -- survey ----------------------------------------------------------------------------------------
def _check_survey(context: CheckContext) -> Checked:
    amplitude = context.settings["ic_amplitude"]
    if not (amplitude != 0.0 and math.isfinite(amplitude)):
        raise context.error("ic_amplitude", f"expected a non-zero modal amplitude, got {amplitude}")
    return Checked(dict(context.settings))


@stage(
    "survey",
    title="design survey: root loci, responses, sensitivity, Bode (Figs. 6-12)",
    check=_check_survey,
    requires=("rom", "design"),
    reads=("flight",),
    long=True,
    output="fig06, fig08-fig12 and the initial-condition response peaks",
    settings=(Setting("ic_amplitude", "float", 0.01, "initial modal displacement of the target mode in Fig. 9"),),
)
def survey_stage(inputs: StageInputs) -> StageOutput:
    from ..design.compensator import load_compensator
    from ..design.survey import FIGURES, design_survey

    design = fcs_upstream(inputs, "design")
    if design.result.get("kind") == "mimo":
        return run_mimo_survey(inputs, load_stage_rom(inputs), design.path("design"))
    _, loop = loop_of(inputs)
    survey = design_survey(
        loop,
        load_compensator(design.path("compensator")),
        inputs.out,
        damping=design.result["requirements"]["damping_target"],
        ic_amplitude=inputs.settings["ic_amplitude"],
        progress=inputs.progress,
    )
    numbers = {
        "output": design.result["output"],
        "initial_condition_response": survey.initial_condition.summary(),
        "peak_input_sensitivity_db": float(20.0 * np.log10(np.max(np.abs(survey.input_sensitivity)))),
    }
    return StageOutput(numbers, {label: FIGURES[label] for label in survey.figures})


# -- simulate --------------------------------------------------------------------------------------
def ic_mode_of(inputs: StageInputs) -> int:
    """The stage's ``ic_mode``, or the design's target mode when unset."""
    mode = inputs.settings["ic_mode"]
    return int(fcs_upstream(inputs, "design").result["target_mode"]) if mode is None else int(mode)


def _ic_mode(context: CheckContext, settings: dict) -> None:
    if settings["ic_mode"] is None:
        settings["ic_mode"] = context.facts.get(f"{family_prefix(context.stage)}design_mode")
    signals = signals_of(context)
    if signals is not None and settings["ic_mode"] is not None:
        n_aero = len(analysis_of(context).aeroelastic_modes) if "rom" in context.facts.values else signals["n_modes"]
        if not 1 <= settings["ic_mode"] <= n_aero:
            raise context.error("ic_mode", f"expected an aeroelastic mode number from 1 to {n_aero}, got {settings['ic_mode']}")
    if not math.isfinite(settings["ic_amplitude"]):
        raise context.error("ic_amplitude", f"expected a finite amplitude, got {settings['ic_amplitude']}")
    if not settings["t_end"] > 0.0:
        raise context.error("t_end", f"expected a positive end time, got {settings['t_end']} s")


def _check_simulate(context: CheckContext) -> Checked:
    s = dict(context.settings)
    _ic_mode(context, s)
    engage = s["engage"] if s["engage"] is not None else context.facts.get(f"{family_prefix(context.stage)}engage_time")
    if not s["oscillation_window"] > 0.0:
        raise context.error("oscillation_window", f"expected a positive window, got {s['oscillation_window']} s")
    if engage is not None:
        if engage < s["oscillation_window"]:
            raise context.error(
                "engage", f"expected the FCS to engage after one oscillation window ({s['oscillation_window']} s), got {engage} s"
            )
        needed = engage + s["oscillation_delay"] + s["oscillation_window"]
        if s["t_end"] < needed:
            raise context.error(
                "t_end",
                f"expected at least {needed:g} s (engage {engage:g} s + oscillation_delay + oscillation_window), got {s['t_end']:g} s",
            )
    return Checked(s)


@stage(
    "simulate",
    title="ROM closed loop with rate limit and saturation (Figs. 13-15)",
    check=_check_simulate,
    requires=("rom", "design"),
    reads=("flight",),
    long=True,
    output="fig13-fig15, simulation.npz, peak deflection and rate, limit intervals, oscillation amplitude before and after engage",
    settings=(
        Setting("t_end", "quantity", "30s", "simulated time", dimension="time", quick="23s"),
        Setting("engage", "quantity", None, "engage time (default: the design's engage_time)", dimension="time"),
        Setting("ic_mode", "int", None, "aeroelastic mode whose shape is the initial deflection (default: the design's target mode)"),
        Setting("ic_amplitude", "float", 0.5, "initial modal displacement u_m(0) (mass-normalised)"),
        Setting("oscillation_window", "quantity", "1s", "window of the oscillation amplitude", dimension="time"),
        Setting(
            "oscillation_delay", "quantity", "5s", "time after engage at which the amplitude after engage is measured", dimension="time"
        ),
    ),
)
def simulate_stage(inputs: StageInputs) -> StageOutput:
    from ..analysis.modes import open_loop_analysis
    from ..fcs.designfile import load_design
    from ..fcs.feedback import fed_back_signals
    from ..sim import fast as fastsim
    from ..sim.closedloop import initial_deflection
    from ..sim.figures import plot_simulation, plot_surfaces

    s = inputs.settings
    rom = load_stage_rom(inputs)
    design = fcs_upstream(inputs, "design")
    fcs = load_design(design.path("design"), rom=rom)
    if s["engage"] is not None:
        fcs = replace(fcs, engage_time=s["engage"])
    system = rom.dimensionalise(condition_of(inputs))
    ic_mode = ic_mode_of(inputs)
    mode = open_loop_analysis(system).mode(ic_mode)
    inputs.progress(0, 2, "closed loop")
    result = fastsim.simulate(
        system,
        fcs.discretise(),
        t_end=s["t_end"],
        q0=initial_deflection(system, mode.structural_name, s["ic_amplitude"]),
        outputs=fcs.sensors,
    )
    inputs.progress(1, 2, "figures")
    figures = plot_simulation(result, fcs.sensors, inputs.out)
    if design.result.get("kind") == "mimo":
        figures["fig14_15_surfaces"] = plot_surfaces(result, inputs.out)
    np.savez(
        inputs.out / "simulation.npz",
        t=result.t,
        outputs=result.outputs,
        output_names=np.array(result.output_names),
        surfaces=np.array(result.surfaces),
        surface_position=result.surface_position,
        surface_command=result.surface_command,
        surface_rate=result.surface_rate,
        hinge_moment=result.hinge_moment,
    )
    numbers = result.summary()
    numbers.update(
        {
            "ic_mode": ic_mode,
            "ic_structural_mode": mode.structural_name,
            "ic_amplitude": s["ic_amplitude"],
            "position_limit_deg": math.degrees(float(np.max(fcs.position_limit))),
            "rate_limit_deg_s": math.degrees(float(np.max(fcs.rate_limit))),
            "oscillation": result.engage_oscillation(fcs.sensors[0], s["oscillation_window"], s["oscillation_delay"]),
            "per_surface": result.per_surface(),
        }
    )
    labels, M_y = fed_back_signals(fcs)
    fed_back = result.outputs @ M_y.T
    numbers["fed_back_signals"] = {
        label: result.engage_oscillation_of(label, fed_back[:, i], s["oscillation_window"], s["oscillation_delay"])
        for i, label in enumerate(labels)
    }
    return StageOutput(numbers, {**{k: Path(v).name for k, v in figures.items()}, "simulation": "simulation.npz"})


# -- verify ----------------------------------------------------------------------------------------
def _check_verify(context: CheckContext) -> Checked:
    s = dict(context.settings)
    if not 0.0 < s["rtol"] < 1e-3:
        raise context.error("rtol", f"expected a relative tolerance between 0 and 1e-3, got {s['rtol']}")
    _ic_mode(context, s)
    return Checked(s)


@stage(
    "verify",
    title="code generation, compilation and test of the compiled FCS on the ROM (Sec. V.A)",
    check=_check_verify,
    requires=("rom", "design"),
    reads=("flight",),
    long=True,
    output="the generated Rust crate, the compiled FCS library (C ABI) and the comparison of every case",
    settings=(
        Setting("t_end", "quantity", "30s", "closed-loop run length", dimension="time", quick="21s"),
        Setting("ic_mode", "int", None, "aeroelastic mode whose shape is the initial deflection (default: the design's target mode)"),
        Setting("ic_amplitude", "float", 1.0, "initial modal displacement"),
        Setting("rtol", "float", RTOL, "agreement required of every signal, relative to its largest value (f64 round-off)"),
    ),
)
def verify_stage(inputs: StageInputs) -> StageOutput:
    from ..analysis.modes import open_loop_analysis
    from ..codegen import provenance
    from ..codegen.build import build
    from ..codegen.verify import verify
    from ..fcs.designfile import load_design

    s = inputs.settings
    rom = load_stage_rom(inputs)
    design_path = fcs_upstream(inputs, "design").path("design")
    design = load_design(design_path, rom=rom)
    fcs = design.discretise()
    system = rom.dimensionalise(condition_of(inputs))
    ic_mode = ic_mode_of(inputs)
    mode = open_loop_analysis(system).mode(ic_mode)
    inputs.progress(0, 2, "generate and compile")
    origin = provenance.collect(fcs, design, design_path)
    built = build(fcs, cache_dir=inputs.out / "fcs", target_dir=inputs.work / "cargo-target", source=str(design_path), origin=origin)
    inputs.progress(1, 2, "compare")
    report = verify(
        fcs, system, t_end=s["t_end"], ic_mode=mode.structural_name, ic_amplitude=s["ic_amplitude"], built=built, rtol=s["rtol"]
    )
    numbers = report.to_dict()
    library = built.library.relative_to(inputs.out)
    crate = built.crate.relative_to(inputs.out)
    numbers.update(
        {
            "library": str(library),
            "library_sha256": file_sha256(built.library),
            "crate": str(crate),
            "header": str(crate / "include" / "asefcs_fcs.h"),
            "n_cases": len(report.cases),
            "ic_mode": ic_mode,
            "t_end_s": s["t_end"],
        }
    )
    return StageOutput(numbers, {"library": str(library), "header": str(crate / "include" / "asefcs_fcs.h")}, passed=report.passed)


# -- the second family (asefcs.pipeline.mimostages): a MIMO design flown beside the SISO one ---------------------
mimo_design_stage = family(design_stage, "FCS design: MIMO oscillation-reduction compensator over several flight conditions")
mimo_survey_stage = family(survey_stage, "MIMO design survey: poles, S and T, disk margin, loops with the others closed, time responses")
mimo_simulate_stage = family(simulate_stage)
mimo_verify_stage = family(verify_stage)
