"""The simulated flight test in the full-order model (the paper's Sec. V, Figs. 18-21): stage ``flight_test``.

The paper's FOM run: the structure starts deflected in the target mode's shape and the FCS is active
throughout. The stage flies the FOM twice from that start, without an FCS and with the compiled
generated FCS library of the ``verify`` stage, loaded over its C ABI (:func:`asefcs.fom.fcslink`'s
``LoadedFcs``, engaged explicitly at t = 0 through ``asefcs_fcs_engage``), called once per FOM step
with the paper's one-step delay (:func:`asefcs.fom.run_fom`). The FOM knows nothing of the FCS's
make-up. The ROM flies the same start open loop (exact ZOH) and closed loop (the sampled-data loop
with the same discrete FCS, :func:`asefcs.fastsim.simulate`), so that ROM and FOM are compared
sample by sample.

Numbers: the oscillation amplitude of the fed-back signal ``oscillation_delay`` after the FCS takes
over (half the peak-to-peak over ``oscillation_window``), with and without the FCS, and their ratio;
the damping of the target mode identified by the eigensystem realisation algorithm
(:func:`asefcs.fom.identify_modes`, Juang & Pappa 1985) from the fed-back signal of the FOM and the
ROM alike, open and closed loop, against the design's prediction; the correlation of the fed-back
signal ROM against FOM, open and closed loop; peak aileron deflection and rate, the intervals in
which the FCS's rate limit and saturation acted, and the wall time of each run. The stage passes
when the amplitude is at least ``min_reduction`` times smaller with the FCS and the identified
closed-loop damping lies within ``damping_tolerance`` of the ROM's.

An engage-while-oscillating scenario (the ROM's Figs. 13-15, engaged at 15 s into a large
oscillation, rate-limited for seconds) is the ``simulate`` stage's, not this check: its reduction 5 s
after engage depends on how long the rate limit holds the surface (1.3x on the example ROM).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from ..errors import UserError
from .config import Setting
from .fcsstages import oscillation_amplitude
from .fomstages import FOM, rom_from_fom, stage_model
from .romstages import load_stage_rom
from .stages import STAGES, CheckContext, Checked, StageInputs, StageOutput

#: Relative tolerance of the limit checks (as :data:`asefcs.sim.LIMIT_TOLERANCE`).
LIMIT_TOLERANCE = 1e-9
#: ERA: sample interval of the identification (the response is decimated to it), its model order and the
#: start of the identification window (past the first transient of the high modes).
IDENTIFY_DT = 0.008
IDENTIFY_ORDER = 24
IDENTIFY_START = 0.2
IDENTIFY_MIN_WINDOW = 2.0


def _check_flight(context: CheckContext) -> Checked:
    s = dict(context.settings)
    if context.facts.get("rom_source") != FOM:
        raise context.error("rom.source", f"the flight test compares the ROM with the FOM it was built from: expected 'fom', got {context.facts.get('rom_source')!r}")
    for name in ("t_end", "ic_amplitude", "oscillation_window", "min_reduction", "damping_tolerance"):
        if not s[name] > 0.0:
            raise context.error(name, f"expected a positive value, got {s[name]}")
    needed = s["oscillation_delay"] + s["oscillation_window"]
    if s["t_end"] < needed:
        raise context.error("t_end", f"expected at least {needed:g} s (oscillation_delay + oscillation_window), got {s['t_end']:g} s")
    fom, sample = context.facts["fom"], context.facts.get("design_sample_time")
    if sample is not None and abs(sample - fom["dt"]) > 0.01 * fom["dt"]:
        raise context.error("design.sample_time", f"the FCS runs once per FOM step: expected the FOM's {fom['dt'] * 1e3:.4g} ms "
                            f"(sample_time = 'fom'), got {sample * 1e3:.4g} ms")
    if fom["n_modes"] < context.facts["signals"]["n_modes"]:
        raise context.error("fom.modes", f"the flight test's FOM needs at least the ROM's {context.facts['signals']['n_modes']} modes, "
                            f"got {fom['n_modes']}")
    if s["ic_mode"] is not None and not 1 <= s["ic_mode"] <= context.facts["signals"]["n_modes"]:
        raise context.error("ic_mode", f"expected a mode of the ROM from 1 to {context.facts['signals']['n_modes']}, got {s['ic_mode']}")
    return Checked(s)


def identified_damping(t: np.ndarray, y: np.ndarray, dt: float, near: complex, start: float) -> tuple[float, float]:
    """(ω rad/s, ζ) of the pole nearest the eigenvalue ``near`` (1/s) identified by ERA from the free response ``y``
    (n_t x channels) from ``start``, decimated to about :data:`IDENTIFY_DT`, each channel scaled to unit RMS.

    Nearest in the complex plane, not in frequency alone: the closed loop has compensator poles beside the
    target mode's (the band-pass of :mod:`asefcs.design` sits at the mode's frequency)."""
    from ..fom import identify_modes

    step = max(1, int(round(IDENTIFY_DT / dt)))
    window = y[t >= start - 1e-12][::step]
    rms = np.sqrt(np.mean(window ** 2, axis=0))
    window = window[:, rms > 1e-12 * rms.max()] / rms[rms > 1e-12 * rms.max()]
    rows = min(80, (len(window) - 1) // 2)
    modes = identify_modes(window, dt * step, IDENTIFY_ORDER, rows=rows)
    return min(modes, key=lambda m: abs(complex(-m[1] * m[0], m[0] * math.sqrt(max(0.0, 1.0 - m[1] ** 2))) - near))


def _pole(freq_hz: float, damping: float) -> complex:
    """The eigenvalue of damped frequency ``freq_hz`` and damping ratio ``damping``."""
    w_d = 2.0 * math.pi * freq_hz
    w_n = w_d / math.sqrt(max(1e-12, 1.0 - damping ** 2))
    return complex(-damping * w_n, w_d)


def _interval(t: np.ndarray, active: np.ndarray):
    idx = np.flatnonzero(active)
    return None if idx.size == 0 else [float(t[idx[0]]), float(t[idx[-1]])]


def _recording(lib, sensors, surfaces):
    """An :class:`~asefcs.fom.FcsLink` over the loaded library that also records its surface commands δrl."""
    from ..fom import FcsLink

    commands = []

    def step(y, r):
        u = np.asarray(lib.step(np.ascontiguousarray(y, float), np.ascontiguousarray(r, float)))
        commands.append(np.asarray(lib.surface_command()))
        return u

    link = FcsLink(step, tuple(sensors), tuple(surfaces), float(lib.dt), int(lib.n_r),
                   lambda: np.asarray(lib.state()), lambda x: lib.set_state(np.ascontiguousarray(x, float)), name="compiled FCS")
    return link, commands


@STAGES.stage("flight_test", title="simulated flight test in the FOM with and without the compiled FCS (Sec. V, Figs. 18-21)",
              check=_check_flight, requires=("fom", "rom", "design", "verify"), reads=("flight",), long=True, fom=True,
              by_default=rom_from_fom,
              output="fig18-fig21, fig21b, flight.npz; amplitude with and without FCS, identified damping, ROM-FOM correlation, "
                     "peak deflection, limit intervals, run times", settings=(
    Setting("t_end", "quantity", "10s", "simulated time of each FOM run", dimension="time", quick="6s"),
    Setting("ic_mode", "int", None, "aeroelastic mode whose structural mode shape is the initial deflection (default: the design's target mode)"),
    Setting("ic_amplitude", "quantity", "0.01m", "largest nodal translation of the initial deflection", dimension="length"),
    Setting("oscillation_window", "quantity", "1s", "window of the oscillation amplitude", dimension="time"),
    Setting("oscillation_delay", "quantity", "5s", "time after the FCS takes over (t = 0) at which the amplitudes are compared", dimension="time"),
    Setting("min_reduction", "float", 3.0, "required ratio of the amplitudes without and with the FCS"),
    Setting("damping_tolerance", "float", 0.2, "allowed relative difference of the identified closed-loop damping, FOM against ROM"),
))
def flight_test_stage(inputs: StageInputs) -> StageOutput:
    from .. import _kernel, fastsim
    from ..analysis import open_loop_analysis
    from ..designfile import load_design
    from ..errors import KernelError
    from ..fom import run_fom
    from ..rombuild.fidelity import correlation, free_response, modal_initial_state
    from .flightfigures import plot_flight_test

    s = inputs.settings
    model = stage_model(inputs.upstream["fom"].result)
    rom = load_stage_rom(inputs)
    design = inputs.upstream["design"].result
    system = rom.at_speed(model.flow.speed, model.flow.rho)
    mode_index = int(design["target_mode"]) if s["ic_mode"] is None else int(s["ic_mode"])
    name = open_loop_analysis(system).mode(mode_index).structural_name
    if name not in model.modes.mode_names or name not in rom.mode_names:
        raise UserError(f"the ROM's mode {name!r} is not a mode of the FOM ({', '.join(model.modes.mode_names)})", field="ic_mode")
    k = model.modes.mode_names.index(name)
    peak = float(np.abs(model.modes.X[:, k].reshape(-1, 6)[:, :3]).max())
    d0 = np.zeros(rom.n_m)
    d0[rom.mode_names.index(name)] = s["ic_amplitude"] / peak
    signal, surfaces = design["output"], list(design["surfaces"])

    inputs.progress(0, 4, "FOM without FCS")
    started = time.perf_counter()
    open_run = run_fom(model, t_end=s["t_end"], ic_mode=k + 1, ic_amplitude=s["ic_amplitude"])
    open_s = time.perf_counter() - started
    inputs.progress(1, 4, "FOM with the compiled FCS")
    try:
        lib = _kernel.LoadedFcs(inputs.upstream["verify"].path("library"))
    except ValueError as exc:
        raise KernelError(str(exc)) from None
    lib.engage()
    link, commands = _recording(lib, lib.sensors, lib.surfaces)
    started = time.perf_counter()
    closed_run = run_fom(model, t_end=s["t_end"], fcs=link, ic_mode=k + 1, ic_amplitude=s["ic_amplitude"])
    closed_s = time.perf_counter() - started

    inputs.progress(2, 4, "ROM")
    t, dt = open_run.series["t"], model.dt
    fcs = load_design(inputs.upstream["design"].path("design"), rom=rom)
    discrete = replace(fcs, engage_time=0.0).discretise()
    started = time.perf_counter()
    _, rom_open_y = free_response(system, d0, dt, t.size)
    rom_closed = fastsim.simulate(system, discrete, t_end=(t.size - 1) * dt, q0=modal_initial_state(system, d0),
                                  outputs=list(rom.output_names))
    rom_s = time.perf_counter() - started
    out_index = rom.output_names.index(signal)
    n = min(t.size, rom_closed.outputs.shape[0])
    t = t[:n]
    fom_open, fom_closed = open_run.signal(signal)[:n], closed_run.signal(signal)[:n]
    rom_open, rom_closed_y = rom_open_y[:n, out_index], rom_closed.outputs[:n, out_index]

    window, delay = s["oscillation_window"], s["oscillation_delay"]
    amp_open = oscillation_amplitude(t, fom_open, delay, window)
    amp_closed = oscillation_amplitude(t, fom_closed, delay, window)
    reduction = amp_open / amp_closed if amp_closed > 0.0 else math.inf
    # Aileron position: the actuator's output δ = u / K_h the FCS applies as hinge moments u (as the ROM's
    # surface position); the structure's own hinge rotation TᵢX d is reported beside it.
    cols = [model.input_names.index(x) for x in surfaces]
    k_h = np.array([fcs.hinge_stiffness[list(fcs.surfaces).index(x)] for x in surfaces])
    defl_open, defl_closed = (r.series["hinge_moment"][:n][:, cols] / k_h for r in (open_run, closed_run))
    rate_open, rate_closed = (np.diff(d, axis=0, prepend=0.0) / dt for d in (defl_open, defl_closed))
    hinge_open, hinge_closed = (r.series["deflection"][:n][:, cols] for r in (open_run, closed_run))
    surface_cols = [list(lib.surfaces).index(x) for x in surfaces]
    command = np.vstack([np.zeros(len(lib.surfaces)), np.array(commands)])[:n][:, surface_cols]
    rate_limit, position_limit = float(np.max(fcs.rate_limit)), float(np.max(fcs.position_limit))
    command_rate = np.diff(command, axis=0, prepend=0.0) / dt
    rate_active = np.any(np.abs(command_rate) >= rate_limit * (1.0 - LIMIT_TOLERANCE), axis=1)
    saturated = np.any(np.abs(command) >= position_limit * (1.0 - LIMIT_TOLERANCE), axis=1)
    rom_limits = rom_closed.rate_limit_active()[:n] | rom_closed.saturation_active()[:n]

    # Damping: ERA after the first transient and after the limits last acted (FOM or ROM), where the loop is linear.
    # (At least IDENTIFY_MIN_WINDOW of it; where the limits act until later, the whole run from IDENTIFY_START.)
    limited = np.flatnonzero(rate_active | saturated | rom_limits)
    start = max(IDENTIFY_START, float(t[limited[-1]]) + IDENTIFY_START if limited.size else 0.0)
    limits_in_window = start > float(t[-1]) - IDENTIFY_MIN_WINDOW
    if limits_in_window:
        start = IDENTIFY_START
    # The fed-back signal: the target mode was chosen for its largest residual there (Sec. IV.A). ERA on every
    # sensor's ay/az, each at unit RMS, spends its order on modes the target's shape barely excites: on the
    # quick demo's 6 s run it put the ROM's closed-loop target at 0.0071 against the eigenvalue's 0.0076.
    target = next(m for m in design["modes"] if m["mode"] == design["target_mode"])
    near_open, near_closed = (_pole(target[f"freq_hz_{x}"], target[f"damping_{x}"]) for x in ("open", "closed"))
    ident = {
        "fom_open": identified_damping(t, fom_open[:, None], dt, near_open, IDENTIFY_START),
        "fom_closed": identified_damping(t, fom_closed[:, None], dt, near_closed, start),
        "rom_open": identified_damping(t, rom_open[:, None], dt, near_open, IDENTIFY_START),
        "rom_closed": identified_damping(t, rom_closed_y[:, None], dt, near_closed, start),
    }
    zeta = {key: value[1] for key, value in ident.items()}
    damping_error = abs(zeta["fom_closed"] - zeta["rom_closed"]) / abs(zeta["rom_closed"])

    inputs.progress(3, 4, "figures")
    series = {"fom_open": fom_open, "fom_closed": fom_closed, "rom_open": rom_open, "rom_closed": rom_closed_y,
              "deflection_open": defl_open, "deflection_closed": defl_closed, "rate_closed": rate_closed}
    files = plot_flight_test(t, series, inputs.out, signal=signal, surfaces=surfaces, position_limit=position_limit, rate_limit=rate_limit)
    np.savez(inputs.out / "flight.npz", t=t, command=command, hinge_open=hinge_open, hinge_closed=hinge_closed, surfaces=np.array(surfaces),
             **{key: value for key, value in series.items()})
    files["flight"] = "flight.npz"
    passed = reduction >= s["min_reduction"] and damping_error <= s["damping_tolerance"]
    numbers = {
        "scenario": "structure deflected in the target mode's shape, FCS active from t = 0 (the paper's FOM run)",
        "signal": signal, "surfaces": surfaces, "ic_mode": mode_index, "ic_structural_mode": name, "ic_amplitude_m": s["ic_amplitude"],
        "t_end_s": float(t[-1]), "dt_s": dt, "steps": int(n - 1), "fcs": "compiled generated library over its C ABI",
        "fcs_library": inputs.upstream["verify"].result["library"], "fcs_design_hash": lib.design_hash, "fcs_faults": int(lib.fault_count),
        "oscillation": {"window_s": window, "delay_s": delay, "amplitude_without_fcs": amp_open, "amplitude_with_fcs": amp_closed,
                        "reduction": reduction, "min_reduction": s["min_reduction"], "met": reduction >= s["min_reduction"]},
        "damping": {"target_frequency_hz": design["target_mode_frequency_hz"],
                    "identified": {key: {"freq_hz": w / (2.0 * math.pi), "damping": z} for key, (w, z) in ident.items()},
                    "design_open": design["target_mode_damping_open"], "design_closed": design["target_mode_damping_closed"],
                    "fom_closed_vs_rom_closed": damping_error, "tolerance": s["damping_tolerance"],
                    "fom_closed_vs_design_closed": abs(zeta["fom_closed"] - design["target_mode_damping_closed"]) / design["target_mode_damping_closed"],
                    "met": damping_error <= s["damping_tolerance"],
                    "closed_loop_window_s": [start, float(t[-1])], "limits_active_in_window": bool(limits_in_window),
                    "method": f"ERA (order {IDENTIFY_ORDER}) on {signal}, "
                              f"decimated to {IDENTIFY_DT * 1e3:g} ms, from {IDENTIFY_START:g} s (open loop) or {IDENTIFY_START:g} s "
                              "after the FCS's limits last acted (closed loop)"},
        "correlation": {"open": correlation(fom_open, rom_open), "closed": correlation(fom_closed, rom_closed_y)},
        "without_fcs": {"peak_deflection_deg": math.degrees(float(np.max(np.abs(defl_open)))),
                        "peak_rate_deg_s": math.degrees(float(np.max(np.abs(rate_open)))), "rate_limit_active_s": None,
                        "saturation_active_s": None, "peak_hinge_rotation_deg": math.degrees(float(np.max(np.abs(hinge_open))))},
        "with_fcs": {"peak_deflection_deg": math.degrees(float(np.max(np.abs(defl_closed)))),
                     "peak_hinge_rotation_deg": math.degrees(float(np.max(np.abs(hinge_closed)))),
                     "peak_command_deg": math.degrees(float(np.max(np.abs(command)))),
                     "peak_rate_deg_s": math.degrees(float(np.max(np.abs(rate_closed)))),
                     "rate_limit_active_s": _interval(t, rate_active), "saturation_active_s": _interval(t, saturated)},
        "position_limit_deg": math.degrees(position_limit), "rate_limit_deg_s": math.degrees(rate_limit),
        "run_time_s": {"fom_without_fcs": open_s, "fom_with_fcs": closed_s, "rom_both": rom_s},
        "fom_steps_per_second": {"without_fcs": open_run.steps_per_second, "with_fcs": closed_run.steps_per_second},
        "passed": passed,
    }
    return StageOutput(numbers, files, passed=passed)
