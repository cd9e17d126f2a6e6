r"""The simulated flight test in the full-order model (the paper's Sec. V, Figs. 18-21).

The paper's FOM run: the structure starts deflected in the target mode's shape and the FCS is active
throughout. :func:`fly` flies the FOM twice from that start, without an FCS and with the compiled
generated FCS library, loaded over its C ABI (``asefcs._kernel.LoadedFcs``, engaged explicitly at
t = 0 through ``asefcs_fcs_engage``), called once per FOM step with the paper's one-step delay
(:func:`asefcs.fom.run_fom`). The FOM knows nothing of the FCS's make-up. The two flights are independent
and fly side by side, the one without FCS on a twin of the model in a second thread (the kernel's step
releases the GIL); each is the run it would be alone, bit for bit. The ROM flies the same start
open loop (exact ZOH) and closed loop (the sampled-data loop with the same discrete FCS,
:func:`asefcs.sim.fast.simulate`), so that ROM and FOM are compared sample by sample.

Numbers (:class:`FlightTest`): the oscillation amplitude of the fed-back signal ``oscillation_delay``
after the FCS takes over (half the peak-to-peak over ``oscillation_window``), with and without the
FCS, and their ratio; the damping of the target mode identified by the eigensystem realisation
algorithm (:func:`asefcs.analysis.identify.identify_modes`, Juang & Pappa 1985) from the fed-back
signal of the FOM and the ROM alike, open and closed loop, against the design's prediction; the
correlation of the fed-back signal ROM against FOM, open and closed loop; peak surface deflection and
rate, the intervals in which the FCS's rate limit and saturation acted, and the wall time of each run (side by
side: each longer than alone, together shorter). The fed-back signal of these numbers is the design's first
sensor; beside them, ``fed_back_signals`` holds the amplitudes of every signal the FCS feeds back (its output mixes,
:func:`asefcs.fcs.feedback.fed_back_signals`) and ``per_surface`` every surface's peaks and the intervals in which
its own rate limit and saturation acted. A design with several target modes flies once per target
(:mod:`asefcs.flighttest.targets`).

An engage-while-oscillating scenario (the ROM's Figs. 13-15, engaged at 15 s into a large
oscillation, rate-limited for seconds) is the ROM simulation's (:mod:`asefcs.sim`), not this check.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from .. import _kernel
from ..analysis.identify import identify_modes
from ..errors import BuildError, ConfigError
from ..fcs.feedback import fed_back_signals
from ..fcs.model import Fcs
from ..fom.fcslink import FcsLink
from ..fom.model import FullOrderModel
from ..fom.run import run_fom
from ..rombuild.fidelity import correlation, free_response, modal_initial_state
from ..sim import fast
from ..sim.closedloop import LIMIT_TOLERANCE, oscillation_amplitude
from ..sim.closedloop import active_interval as interval

#: ERA: sample interval of the identification (the response is decimated to it), its model order and the
#: start of the identification window (past the first transient of the high modes).
IDENTIFY_DT = 0.008
IDENTIFY_ORDER = 24
IDENTIFY_START = 0.2
IDENTIFY_MIN_WINDOW = 2.0


@dataclass(frozen=True)
class TargetMode:
    """The design's target mode, open and closed loop, as the design predicts it (Hz and damping ratio)."""

    freq_hz_open: float
    damping_open: float
    freq_hz_closed: float
    damping_closed: float

    @classmethod
    def of_design(cls, design: dict) -> TargetMode:
        """From the numbers of a design (``modes`` and ``target_mode``, :meth:`asefcs.design.loop.LoopReport.to_json`)."""
        target = next(m for m in design["modes"] if m["mode"] == design["target_mode"])
        return cls(target["freq_hz_open"], target["damping_open"], target["freq_hz_closed"], target["damping_closed"])

    @classmethod
    def of_mimo_design(cls, design: dict, structural_mode: str, altitude_m: float) -> TargetMode:
        """Mode ``structural_mode`` of a MIMO design (:meth:`asefcs.design.mimocheck.MimoReport.to_json`) at its design
        point nearest ``altitude_m``."""
        point = min(design["points"], key=lambda p: abs(p["altitude_m"] - altitude_m))
        mode = next(m for m in point["modes"] if m["structural_mode"] == structural_mode)
        return cls(mode["freq_hz_open"], mode["damping_open"], mode["freq_hz_closed"], mode["damping_closed"])

    def pole(self, loop: str) -> complex:
        """The eigenvalue of the open or closed loop's target mode (1/s)."""
        freq, zeta = (self.freq_hz_open, self.damping_open) if loop == "open" else (self.freq_hz_closed, self.damping_closed)
        w_d = 2.0 * math.pi * freq
        w_n = w_d / math.sqrt(max(1e-12, 1.0 - zeta**2))
        return complex(-zeta * w_n, w_d)


@dataclass(frozen=True)
class FlightTest:
    """The flight test's ``numbers`` (JSON-able, module docstring) and its time ``series`` (Figs. 18-21)."""

    t: np.ndarray
    numbers: dict
    series: dict[str, np.ndarray]

    @property
    def reduction(self) -> float:
        return self.numbers["oscillation"]["reduction"]

    @property
    def damping_error(self) -> float:
        """|ζ_FOM − ζ_ROM| / |ζ_ROM| of the closed loop's identified target damping."""
        return self.numbers["damping"]["fom_closed_vs_rom_closed"]


def identified_damping(t: np.ndarray, y: np.ndarray, dt: float, near: complex, start: float) -> tuple[float, float]:
    """(ω rad/s, ζ) of the pole nearest the eigenvalue ``near`` (1/s) identified by ERA from the free response ``y``
    (n_t x channels) from ``start``, decimated to about :data:`IDENTIFY_DT`, each channel scaled to unit RMS.

    Nearest in the complex plane, not in frequency alone: the closed loop has compensator poles beside the
    target mode's (the band-pass of :mod:`asefcs.design.automatic` sits at the mode's frequency)."""
    step = max(1, int(round(IDENTIFY_DT / dt)))
    window = y[t >= start - 1e-12][::step]
    rms = np.sqrt(np.mean(window**2, axis=0))
    window = window[:, rms > 1e-12 * rms.max()] / rms[rms > 1e-12 * rms.max()]
    rows = min(80, (len(window) - 1) // 2)
    modes = identify_modes(window, dt * step, IDENTIFY_ORDER, rows=rows)
    return min(modes, key=lambda m: abs(complex(-m[1] * m[0], m[0] * math.sqrt(max(0.0, 1.0 - m[1] ** 2))) - near))


def _timed(run, *args, **kwargs):
    """(``run(*args, **kwargs)``, its wall time in s)."""
    started = time.perf_counter()
    return run(*args, **kwargs), time.perf_counter() - started


class _StepCount:
    """The steps of both FOM flights so far, told to ``progress`` as one count of ``total``."""

    def __init__(self, total: int, progress):
        self.total, self.progress, self.half = total, progress, total // 2
        self._done = {"open": 0, "closed": 0}
        self._lock = threading.Lock()

    def _tell(self, which: str, n: int) -> None:
        with self._lock:
            self._done[which] = n
            done = sum(self._done.values())
        self.progress(done, self.total, "FOM without and with the compiled FCS")

    def open(self, n: int, n_steps: int) -> None:
        self._tell("open", n)

    def closed(self, n: int, n_steps: int) -> None:
        self._tell("closed", n)


def amplitude_reduction(t: np.ndarray, without: np.ndarray, with_fcs: np.ndarray, delay: float, window: float) -> dict:
    """The oscillation amplitude of one signal ``delay`` after the FCS takes over, without and with it, and their ratio."""
    amp_open = oscillation_amplitude(t, without, delay, window)
    amp_closed = oscillation_amplitude(t, with_fcs, delay, window)
    return {
        "amplitude_without_fcs": amp_open,
        "amplitude_with_fcs": amp_closed,
        "reduction": amp_open / amp_closed if amp_closed > 0.0 else math.inf,
    }


def _peak_deg(x: np.ndarray) -> float:
    return math.degrees(float(np.max(np.abs(x))))


def surface_activity(t: np.ndarray, without: dict, with_fcs: dict, rate_limit: float, position_limit: float) -> dict:
    """One surface's peak position (the actuator output u/K_h), rate and hinge rotation without and with the FCS, and
    when its command δrl moved at the rate limit or sat at the position limit (rad in, degrees out)."""
    dt = float(t[1] - t[0])
    rate = np.diff(with_fcs["deflection"], prepend=0.0) / dt
    command = with_fcs["command"]
    rate_active = np.abs(np.diff(command, prepend=0.0) / dt) >= rate_limit * (1.0 - LIMIT_TOLERANCE)
    saturated = np.abs(command) >= position_limit * (1.0 - LIMIT_TOLERANCE)
    return {
        "without_fcs": {
            "peak_deflection_deg": _peak_deg(without["deflection"]),
            "peak_rate_deg_s": _peak_deg(np.diff(without["deflection"], prepend=0.0) / dt),
            "peak_hinge_rotation_deg": _peak_deg(without["hinge"]),
        },
        "with_fcs": {
            "peak_deflection_deg": _peak_deg(with_fcs["deflection"]),
            "peak_rate_deg_s": _peak_deg(rate),
            "peak_command_deg": _peak_deg(command),
            "peak_hinge_rotation_deg": _peak_deg(with_fcs["hinge"]),
            "rate_limit_active_s": interval(t, rate_active),
            "rate_limit_active_duration_s": float(np.count_nonzero(rate_active) * dt),
            "saturation_active_s": interval(t, saturated),
            "saturation_active_duration_s": float(np.count_nonzero(saturated) * dt),
        },
        "position_limit_deg": math.degrees(position_limit),
        "rate_limit_deg_s": math.degrees(rate_limit),
    }


def open_library(path: Path, design_hash: str) -> _kernel.LoadedFcs:
    """The compiled FCS at ``path``, refused unless it reports the design hash ``design_hash``."""
    library = _kernel.LoadedFcs(Path(path))
    if library.design_hash != design_hash:
        raise BuildError(f"{path}: the library was built for design {library.design_hash}, not {design_hash}")
    return library


def _recording(library, sensors, surfaces) -> tuple[FcsLink, list]:
    """An :class:`~asefcs.fom.fcslink.FcsLink` over the loaded library that also records its surface commands δrl."""
    commands = []

    def step(y, r):
        u = np.asarray(library.step(np.ascontiguousarray(y, float), np.ascontiguousarray(r, float)))
        commands.append(np.asarray(library.surface_command()))
        return u

    link = FcsLink(
        step,
        tuple(sensors),
        tuple(surfaces),
        float(library.dt),
        int(library.n_r),
        lambda: np.asarray(library.state()),
        lambda x: library.set_state(np.ascontiguousarray(x, float)),
        name="compiled FCS",
    )
    return link, commands


def initial_deflection(model, rom, structural_mode: str, amplitude: float) -> tuple[int, np.ndarray]:
    """(FOM mode number, ROM modal deflection d₀) of the structure deflected in ``structural_mode``'s shape so that
    its largest nodal translation is ``amplitude`` (m)."""
    if structural_mode not in model.modes.mode_names or structural_mode not in rom.mode_names:
        raise ConfigError(
            f"the ROM's mode {structural_mode!r} is not a mode of the FOM ({', '.join(model.modes.mode_names)})", field="ic_mode"
        )
    k = model.modes.mode_names.index(structural_mode)
    peak = float(np.abs(model.modes.X[:, k].reshape(-1, 6)[:, :3]).max())
    d0 = np.zeros(rom.n_m)
    d0[rom.mode_names.index(structural_mode)] = amplitude / peak
    return k + 1, d0


def fly(
    model,
    system,
    fcs: Fcs,
    library: _kernel.LoadedFcs,
    target: TargetMode,
    *,
    structural_mode: str,
    t_end: float,
    ic_amplitude: float,
    oscillation_window: float,
    oscillation_delay: float,
    progress=lambda done, total, what: None,
) -> FlightTest:
    """The flight test of the compiled ``library`` of ``fcs`` (module docstring) in the FOM ``model``, against the
    ROM ``system`` at the FOM's flow; the fed-back signal is the design's first sensor. Its linear algebra (the ROM's
    eigenvalues, ERA's SVDs, a hundred or so states) runs on one BLAS thread: faster than two, and the second core
    flies the other FOM run."""
    with threadpool_limits(limits=1, user_api="blas"):
        return _fly(
            model, system, fcs, library, target, structural_mode, t_end, ic_amplitude, oscillation_window, oscillation_delay, progress
        )


def _fly(
    model, system, fcs, library, target, structural_mode, t_end, ic_amplitude, oscillation_window, oscillation_delay, progress
) -> FlightTest:
    rom = system.rom
    fom_mode, d0 = initial_deflection(model, rom, structural_mode, ic_amplitude)
    signal, surfaces = fcs.sensors[0], list(fcs.surfaces)

    library.reset()
    library.engage()
    link, commands = _recording(library, library.sensors, library.surfaces)
    steps = _StepCount(2 * int(round(t_end / model.dt)), progress)
    # The two flights are independent: the one without FCS flies a twin of the model (built from the same files,
    # bitwise the same kernel) in a second thread while this one flies the FCS; the kernel's step releases the GIL.
    twin = FullOrderModel(model.config, model.flow, dt=model.dt)
    with ThreadPoolExecutor(max_workers=1) as pool:
        without = pool.submit(_timed, run_fom, twin, t_end=t_end, ic_mode=fom_mode, ic_amplitude=ic_amplitude, on_step=steps.open)
        closed_run, closed_s = _timed(
            run_fom, model, t_end=t_end, fcs=link, ic_mode=fom_mode, ic_amplitude=ic_amplitude, on_step=steps.closed
        )
        open_run, open_s = without.result()

    progress(2 * steps.half, 2 * steps.half, "ROM")
    t, dt = open_run.series["t"], model.dt
    discrete = replace(fcs, engage_time=0.0).discretise()
    started = time.perf_counter()
    _, rom_open_y = free_response(system, d0, dt, t.size)
    rom_closed = fast.simulate(
        system, discrete, t_end=(t.size - 1) * dt, q0=modal_initial_state(system, d0), outputs=list(rom.output_names)
    )
    rom_s = time.perf_counter() - started
    out_index = rom.output_names.index(signal)
    n = min(t.size, rom_closed.outputs.shape[0])
    t = t[:n]
    fom_open, fom_closed = open_run.signal(signal)[:n], closed_run.signal(signal)[:n]
    rom_open, rom_closed_y = rom_open_y[:n, out_index], rom_closed.outputs[:n, out_index]

    amplitudes = amplitude_reduction(t, fom_open, fom_closed, oscillation_delay, oscillation_window)
    # Surface position: the actuator's output δ = u / K_h the FCS applies as hinge moments u (as the ROM's
    # surface position); the structure's own hinge rotation TᵢX d is reported beside it.
    cols = [model.input_names.index(x) for x in surfaces]
    k_h = np.asarray(fcs.hinge_stiffness, dtype=float)
    defl_open, defl_closed = (r.series["hinge_moment"][:n][:, cols] / k_h for r in (open_run, closed_run))
    rate_open, rate_closed = (np.diff(d, axis=0, prepend=0.0) / dt for d in (defl_open, defl_closed))
    hinge_open, hinge_closed = (r.series["deflection"][:n][:, cols] for r in (open_run, closed_run))
    surface_cols = [list(library.surfaces).index(x) for x in surfaces]
    command = np.vstack([np.zeros(len(library.surfaces)), np.array(commands)])[:n][:, surface_cols]
    rate_limit, position_limit = np.asarray(fcs.rate_limit, float), np.asarray(fcs.position_limit, float)
    command_rate = np.diff(command, axis=0, prepend=0.0) / dt
    rate_active = np.any(np.abs(command_rate) >= rate_limit * (1.0 - LIMIT_TOLERANCE), axis=1)
    saturated = np.any(np.abs(command) >= position_limit * (1.0 - LIMIT_TOLERANCE), axis=1)
    rom_limits = rom_closed.rate_limit_active()[:n] | rom_closed.saturation_active()[:n]
    labels, M_y = fed_back_signals(fcs)
    fed_open, fed_closed = (np.column_stack([r.signal(x)[:n] for x in fcs.sensors]) @ M_y.T for r in (open_run, closed_run))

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
    near_open, near_closed = target.pole("open"), target.pole("closed")
    ident = {
        "fom_open": identified_damping(t, fom_open[:, None], dt, near_open, IDENTIFY_START),
        "fom_closed": identified_damping(t, fom_closed[:, None], dt, near_closed, start),
        "rom_open": identified_damping(t, rom_open[:, None], dt, near_open, IDENTIFY_START),
        "rom_closed": identified_damping(t, rom_closed_y[:, None], dt, near_closed, start),
    }
    zeta = {key: value[1] for key, value in ident.items()}
    damping_error = abs(zeta["fom_closed"] - zeta["rom_closed"]) / abs(zeta["rom_closed"])
    series = {
        "fom_open": fom_open,
        "fom_closed": fom_closed,
        "rom_open": rom_open,
        "rom_closed": rom_closed_y,
        "deflection_open": defl_open,
        "deflection_closed": defl_closed,
        "rate_closed": rate_closed,
        "command": command,
        "hinge_open": hinge_open,
        "hinge_closed": hinge_closed,
        "fed_back_open": fed_open,
        "fed_back_closed": fed_closed,
    }
    numbers = {
        "scenario": "structure deflected in the target mode's shape, FCS active from t = 0 (the paper's FOM run)",
        "signal": signal,
        "surfaces": surfaces,
        "ic_structural_mode": structural_mode,
        "ic_amplitude_m": ic_amplitude,
        "t_end_s": float(t[-1]),
        "dt_s": dt,
        "steps": int(n - 1),
        "fcs": "compiled generated library over its C ABI",
        "fcs_design_hash": library.design_hash,
        "fcs_faults": int(library.fault_count),
        "oscillation": {
            "window_s": oscillation_window,
            "delay_s": oscillation_delay,
            **amplitudes,
        },
        "damping": {
            "target_frequency_hz": target.freq_hz_open,
            "identified": {key: {"freq_hz": w / (2.0 * math.pi), "damping": z} for key, (w, z) in ident.items()},
            "design_open": target.damping_open,
            "design_closed": target.damping_closed,
            "fom_closed_vs_rom_closed": damping_error,
            "fom_closed_vs_design_closed": abs(zeta["fom_closed"] - target.damping_closed) / target.damping_closed,
            "closed_loop_window_s": [start, float(t[-1])],
            "limits_active_in_window": bool(limits_in_window),
            "method": f"ERA (order {IDENTIFY_ORDER}) on {signal}, "
            f"decimated to {IDENTIFY_DT * 1e3:g} ms, from {IDENTIFY_START:g} s (open loop) or {IDENTIFY_START:g} s "
            "after the FCS's limits last acted (closed loop)",
        },
        "correlation": {"open": correlation(fom_open, rom_open), "closed": correlation(fom_closed, rom_closed_y)},
        "without_fcs": {
            "peak_deflection_deg": math.degrees(float(np.max(np.abs(defl_open)))),
            "peak_rate_deg_s": math.degrees(float(np.max(np.abs(rate_open)))),
            "rate_limit_active_s": None,
            "saturation_active_s": None,
            "peak_hinge_rotation_deg": math.degrees(float(np.max(np.abs(hinge_open)))),
        },
        "with_fcs": {
            "peak_deflection_deg": math.degrees(float(np.max(np.abs(defl_closed)))),
            "peak_hinge_rotation_deg": math.degrees(float(np.max(np.abs(hinge_closed)))),
            "peak_command_deg": math.degrees(float(np.max(np.abs(command)))),
            "peak_rate_deg_s": math.degrees(float(np.max(np.abs(rate_closed)))),
            "rate_limit_active_s": interval(t, rate_active),
            "saturation_active_s": interval(t, saturated),
        },
        "position_limit_deg": math.degrees(float(np.max(position_limit))),
        "rate_limit_deg_s": math.degrees(float(np.max(rate_limit))),
        "fed_back_signals": {
            label: amplitude_reduction(t, fed_open[:, i], fed_closed[:, i], oscillation_delay, oscillation_window)
            for i, label in enumerate(labels)
        },
        "per_surface": {
            name: surface_activity(
                t,
                {"deflection": defl_open[:, i], "hinge": hinge_open[:, i]},
                {"deflection": defl_closed[:, i], "hinge": hinge_closed[:, i], "command": command[:, i]},
                float(rate_limit[i]),
                float(position_limit[i]),
            )
            for i, name in enumerate(surfaces)
        },
        "run_time_s": {"fom_without_fcs": open_s, "fom_with_fcs": closed_s, "rom_both": rom_s},
        "fom_steps_per_second": {"without_fcs": open_run.steps_per_second, "with_fcs": closed_run.steps_per_second},
    }
    return FlightTest(t=t, numbers=numbers, series=series)
