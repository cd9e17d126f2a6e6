"""The MIMO branch of the FCS stages: ``[design] kind = "mimo"`` (docs/mimo.md), and the second family of FCS stages.

With ``kind = "mimo"`` the ``design`` stage designs one fixed-order compensator from the input mixes ``inputs`` to
the fed-back signals ``outputs`` for the target modes ``targets`` (``"MODE:DAMPING"``) at every altitude of
``altitudes`` (default the ``[flight]`` altitude) at once (:func:`asefcs.design.mimodesign.design_mimo`) and writes
its design file; ``survey`` draws the MIMO survey (:mod:`asefcs.design.surveymimo`); ``simulate``, ``verify`` and
``flight_test`` fly its design file as they fly a SISO one, the flight test once per target mode
(:mod:`asefcs.flighttest.targets`).

:data:`FAMILY` prefixes a second family of the FCS stages (``mimo_design``, ``mimo_survey``, ``mimo_simulate``,
``mimo_verify``, ``mimo_flight_test``; sections of the same names, ``kind`` defaulting to ``"mimo"``), so that one
run flies a SISO and a MIMO design side by side (``asefcs demo --mimo``). They are run only when listed in
``[pipeline] stages``.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..errors import UserError
from .config import Setting
from .stages import CheckContext, Stage, StageInputs, StageOutput, Upstream

#: The prefix of the second family of FCS stages.
FAMILY = "mimo_"
#: Settings only a MIMO design reads, and the SISO ones it refuses.
MIMO_ONLY = ("inputs", "outputs", "targets", "altitudes", "iterations")
SISO_ONLY = ("input", "output", "mode", "damping", "compensator", "restarts", "seed")


def family_prefix(stage_name: str) -> str:
    """:data:`FAMILY` for a stage of the second family, else ``""``: the prefix of the facts its checks share."""
    return FAMILY if stage_name.startswith(FAMILY) else ""


def fcs_upstream(inputs: StageInputs, base: str) -> Upstream:
    """The upstream stage ``base`` (``"design"``, ``"verify"``) of this stage's family."""
    return inputs.upstream[base] if base in inputs.upstream else inputs.upstream[FAMILY + base]


def family(stage: Stage, title: str | None = None) -> Stage:
    """The stage ``stage`` of the second family: its name and the FCS stages it requires prefixed, ``kind`` "mimo";
    ``title`` in place of the stage's own."""
    fcs = ("design", "survey", "simulate", "verify", "flight_test")
    settings = tuple(replace(s, default="mimo") if s.name == "kind" else s for s in stage.settings)
    return replace(
        stage,
        name=FAMILY + stage.name,
        title=f"{title or stage.title} (second FCS)",
        requires=tuple(FAMILY + r if r in fcs else r for r in stage.requires),
        settings=settings,
        by_default=lambda sections: False,
    )


def design_settings() -> tuple[Setting, ...]:
    """The settings of ``[design]`` that choose and describe a MIMO design."""
    from ..design.mimotune import ITERATIONS

    return (
        Setting("kind", "choice", "siso", "'siso' (one input mix, one signal) or 'mimo' (docs/mimo.md)", choices=("siso", "mimo")),
        Setting("inputs", "strings", None, "MIMO: input mixes, e.g. ['ail_left-ail_right', 'flap_left-flap_right']"),
        Setting("outputs", "strings", None, "MIMO: fed-back IMU signals or mixes, e.g. ['nose.ay', 'wingtip_left.az-wingtip_right.az']"),
        Setting("targets", "strings", None, "MIMO: target modes and damping ratios 'MODE:DAMPING', e.g. ['11:0.03', '8:0.01']"),
        Setting(
            "altitudes",
            "strings",
            None,
            "MIMO: design altitudes, the first numbering the target modes, e.g. ['10000ft', '0ft'] (default the [flight] altitude)",
        ),
        Setting("iterations", "int", ITERATIONS, "MIMO: optimiser iterations per stage of the tuning"),
    )


def check_mimo_design(context: CheckContext, s: dict, signals: dict | None) -> dict:
    """The checks of a MIMO design's settings ``s`` (resolved in place); one-line errors naming the field."""
    from ..design.mimocheck import LOSS_TOLERANCE
    from ..design.mimodesign import parse_targets
    from ..fcs.mixer import mixer
    from ..units import parse_quantity
    from .flight import flight_condition
    from .romstages import analysis_of

    explicit = context.config.explicit.get(context.stage, frozenset())
    for name in SISO_ONLY:
        if name in explicit:
            raise context.error(name, "a SISO setting: a design of kind = 'mimo' takes inputs, outputs and targets")
    for name in ("inputs", "outputs", "targets"):
        if not s[name]:
            raise context.error(name, "expected a non-empty list for a design of kind = 'mimo'")
    if "order" not in explicit:
        s["order"] = None
    if "loss_tolerance" not in explicit:
        s["loss_tolerance"] = LOSS_TOLERANCE
    if s["iterations"] < 1:
        raise context.error("iterations", f"expected a positive count, got {s['iterations']}")
    try:
        s["targets"] = tuple(f"{m}:{z}" for m, z in parse_targets(s["targets"], field="targets"))
    except UserError as error:
        raise context.error("targets", error.reason) from None
    targets = parse_targets(s["targets"])
    if len({m for m, _ in targets}) < len(targets):
        raise context.error("targets", f"a target mode is given twice: {list(s['targets'])}")
    for _, zeta in targets:
        if not 0.0 < zeta < 1.0:
            raise context.error("targets", f"expected damping ratios between 0 and 1, got {zeta}")
    if s["order"] is not None and not 2 * len(targets) <= s["order"]:
        raise context.error("order", f"expected at least 2 states per target mode ({2 * len(targets)}), got {s['order']}")
    if s["altitudes"] is None:
        condition = flight_condition(context)
        if condition.altitude is None or not math.isfinite(condition.altitude):
            raise context.error("altitudes", "the [flight] condition has no ISA altitude: give the design altitudes")
        s["altitudes"] = (condition.altitude,)
    else:
        try:
            s["altitudes"] = tuple(parse_quantity(a, "length", field="altitudes") for a in s["altitudes"])
        except UserError as error:
            raise context.error("altitudes", error.reason) from None
        if not s["altitudes"] or len(set(s["altitudes"])) < len(s["altitudes"]):
            raise context.error("altitudes", f"expected distinct altitudes, got {list(s['altitudes'])}")
    if signals is not None:
        for name, names, kind in (("inputs", signals["input_names"], "surface"), ("outputs", signals["output_names"], "signal")):
            try:
                mixer(list(s[name]), names, field=name, kind=kind)
            except UserError as error:
                raise context.error(name, error.reason) from None
        if s["hinge_stiffness"] is None and not signals["hinge_stiffness"]:
            raise context.error("hinge_stiffness", "the ROM has no hinge_stiffness: give the surfaces' torsional stiffness in N m/rad")
        n_aero = len(analysis_of(context).aeroelastic_modes) if "rom" in context.facts.values else signals["n_modes"]
        for mode, _ in targets:
            if not 1 <= mode <= n_aero:
                raise context.error("targets", f"expected aeroelastic mode numbers from 1 to {n_aero}, got {mode}")
    s["mode"] = targets[0][0]
    return s


def mimo_request(settings: dict):
    """The :class:`~asefcs.design.mimodesign.MimoRequest` of a checked MIMO design's settings (or of its stored copy)."""
    from ..design.mimodesign import MimoRequest, parse_targets

    return MimoRequest(
        inputs=tuple(settings["inputs"]),
        outputs=tuple(settings["outputs"]),
        targets=parse_targets(settings["targets"]),
        altitudes=tuple(float(a) for a in settings["altitudes"]),
        order=settings["order"],
        actuator=settings["actuator"],
        hinge_stiffness=settings["hinge_stiffness"],
        sample_time=float(settings["sample_time"]),
        engage_time=float(settings["engage_time"]),
        rate_limit=float(settings["rate_limit"]),
        position_limit=float(settings["position_limit"]),
        discretisation=settings["discretisation"],
        loss_tolerance=float(settings["loss_tolerance"]),
        iterations=int(settings["iterations"]),
    )


#: The settings of a MIMO design stored with its numbers, from which the later stages rebuild its plants.
REQUEST_FIELDS = (
    "inputs",
    "outputs",
    "targets",
    "altitudes",
    "order",
    "actuator",
    "hinge_stiffness",
    "sample_time",
    "engage_time",
    "rate_limit",
    "position_limit",
    "discretisation",
    "loss_tolerance",
    "iterations",
)


def run_mimo_design(inputs: StageInputs, rom) -> StageOutput:
    """The MIMO design stage: the design (:func:`~asefcs.design.mimodesign.design_mimo`), its design file, Figs. 7, 16, 17."""
    from ..design.mimodesign import design_mimo
    from ..fcs.figures import plot_block_diagrams
    from .flight import condition_of

    s = inputs.settings
    inputs.progress(0, 2, "structured multi-model tuning")
    outcome = design_mimo(rom, mimo_request(s))
    outcome.save(inputs.out / "design.json")
    inputs.progress(1, 2, "figures")
    figures = plot_block_diagrams(outcome.fcs, inputs.out, plant=f"{' + '.join(s['inputs'])} → {' + '.join(s['outputs'])}")
    first = outcome.numbers["points"][0]["requirements"]["targets"]
    numbers = {
        "kind": "mimo",
        **outcome.numbers,
        "flight_altitude_m": condition_of(inputs).altitude,
        "target_mode": int(next(iter(first.values()))["mode"]),
        "target_modes": [{"structural_mode": name, "mode": t["mode"], "damping_target": t["damping_target"]} for name, t in first.items()],
        "request": {k: s[k] for k in REQUEST_FIELDS},
    }
    return StageOutput(numbers, {"design": "design.json", **figures}, passed=outcome.met)


def mimo_plants(rom, design: dict):
    """The loop plants and the requirements of a MIMO design at its design points, and its compensator as designed."""
    from ..design.mimodesign import plants_of, requirements_of

    request = mimo_request(design["request"])
    plants = plants_of(rom, request)
    return plants, requirements_of(plants[0], request)


def run_mimo_survey(inputs: StageInputs, rom, design_path) -> StageOutput:
    """The MIMO survey (:func:`asefcs.design.surveymimo.mimo_survey`) at the first design point."""
    import control

    from ..design.surveymimo import mimo_survey
    from ..fcs.designfile import load_design

    design = fcs_upstream(inputs, "design").result
    plants, requirements = mimo_plants(rom, design)
    fcs = load_design(design_path, rom=rom)
    compensator = control.ss(*fcs.blocks["comp"].realisation())
    survey = mimo_survey(plants[0], compensator, requirements, inputs.out, progress=inputs.progress)
    return StageOutput(survey.numbers, survey.figures)
