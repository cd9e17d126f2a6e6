r"""The ROM closed loop in plain Python: the specification of the sampled-data loop (Figs. 13-15).

:func:`simulate` runs the ROM of Eq. (12) discretised exactly by ZOH, dense, with the reference FCS
(:class:`~asefcs.fcs.reference.ReferenceFcs`) in the loop, as in the paper's Figs. 13-15: the
structure starts deflected in a mode shape, the FCS engages at its ``engage_step``. The Rust fast
path (:mod:`asefcs.sim.fast`) must agree with it to 1e-10 relative on every signal.

Timing: at sample k (t_k = k dt) the plant gives y_k = C q_k + D u_k with u_k the hinge moment held
over [t_k, t_{k+1}); the FCS turns y_k into its output, applied over [t_{k+1}, t_{k+2}) (one-step
delay, u = 0 over the first sample); q_{k+1} = A_d q_k + B_d u_k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..fcs.model import DiscreteFcs
from ..fcs.reference import ReferenceFcs
from ..inputs import unknown_name
from ..lti import zoh

#: A limit counts as active when the recorded command reaches it to this relative tolerance.
LIMIT_TOLERANCE = 1e-9


def plant_matrices(system, surfaces, outputs) -> tuple[np.ndarray, ...]:
    """(N, G_s, C_y, D_y): Eq. (8) with the columns of ``surfaces`` and the IMU rows of Eq. (10)-(11) named ``outputs``."""
    rom = system.rom
    for name, kind, names, known in (("surfaces", "surface", surfaces, rom.input_names), ("outputs", "signal", outputs, rom.output_names)):
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ConfigError(f"{unknown_name(kind, unknown[0], known)} (not in the ROM)", field=name)
    cols = [rom.input_names.index(s) for s in surfaces]
    rows = [rom.output_names.index(o) for o in outputs]
    S = system.imu_selection
    return system.N, system.G[:, cols], (S @ system.Z)[rows], (S @ system.D)[np.ix_(rows, cols)]


def initial_deflection(system, mode: int | str, amplitude: float) -> np.ndarray:
    """q(0) = [w_r, u̇_m, u_m] = [0, 0, amplitude e_k]: the structure deflected in mode k (1-based or by name)."""
    rom = system.rom
    if isinstance(mode, str):
        if mode not in rom.mode_names:
            raise ConfigError(unknown_name("mode", mode, rom.mode_names), field="--ic-mode")
        k = rom.mode_names.index(mode)
    else:
        if not 1 <= int(mode) <= rom.n_m:
            raise ConfigError(f"expected a mode number 1..{rom.n_m}, got {mode}", field="--ic-mode")
        k = int(mode) - 1
    q0 = np.zeros(system.n_q)
    q0[rom.n_w + rom.n_m + k] = amplitude
    return q0


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Recorded closed loop, one row per sample t_k = k dt.

    ``outputs`` (n_t, n_out) IMU signals named ``output_names``; ``fcs_output`` (n_t, n_u) the hinge
    moments the FCS computed at t_k (applied over [t_{k+1}, t_{k+2})); ``surface_command`` δrl
    after saturation and rate limit (rad); ``final_state`` the plant state after the last sample.
    """

    dt: float
    output_names: tuple[str, ...]
    surfaces: tuple[str, ...]
    outputs: np.ndarray
    fcs_output: np.ndarray
    surface_command: np.ndarray
    final_state: np.ndarray
    hinge_stiffness: np.ndarray
    position_limit: np.ndarray
    rate_limit: np.ndarray
    engage_time: float | None
    fault: bool = False

    @property
    def t(self) -> np.ndarray:
        return self.dt * np.arange(self.outputs.shape[0])

    def output(self, name: str) -> np.ndarray:
        return self.outputs[:, self.output_names.index(name)]

    @property
    def hinge_moment(self) -> np.ndarray:
        """The hinge moments acting on the ROM over [t_k, t_{k+1}): the FCS output one sample late."""
        return np.vstack([np.zeros((1, self.fcs_output.shape[1])), self.fcs_output[:-1]])

    @property
    def surface_position(self) -> np.ndarray:
        """Surface deflection δ (rad), the actuator output: u / Kh."""
        return self.fcs_output / self.hinge_stiffness

    @property
    def surface_rate(self) -> np.ndarray:
        """(δ_k − δ_{k−1}) / dt (rad/s), δ_{−1} = 0."""
        return np.diff(self.surface_position, axis=0, prepend=0.0) / self.dt

    @property
    def command_rate(self) -> np.ndarray:
        """(δrl_k − δrl_{k−1}) / dt (rad/s), bounded by the rate limit."""
        return np.diff(self.surface_command, axis=0, prepend=0.0) / self.dt

    def rate_limit_active(self) -> np.ndarray:
        """(n_t,) True where some surface command moved at the rate limit."""
        return np.any(np.abs(self.command_rate) >= self.rate_limit * (1.0 - LIMIT_TOLERANCE), axis=1)

    def saturation_active(self) -> np.ndarray:
        """(n_t,) True where some surface command is held at the position limit.

        This is where the saturation limits the surface; the command before the limits may exceed
        the position limit longer while the rate limit is still walking the surface towards it.
        """
        return np.any(np.abs(self.surface_command) >= self.position_limit * (1.0 - LIMIT_TOLERANCE), axis=1)

    def engage_oscillation(self, signal: str, window: float, delay: float) -> dict:
        """The oscillation of ``signal`` (:func:`oscillation_amplitude` over ``window``) just before engage, ``delay``
        after it and at the end of the run, and the reduction before / after."""
        return self.engage_oscillation_of(signal, self.output(signal), window, delay)

    def engage_oscillation_of(self, signal: str, y: np.ndarray, window: float, delay: float) -> dict:
        """:meth:`engage_oscillation` of the recorded samples ``y`` of any signal, e.g. a fed-back mix of outputs."""
        t, engage = self.t, self.engage_time if self.engage_time is not None else 0.0
        before = oscillation_amplitude(t, y, engage - window, window)
        after = oscillation_amplitude(t, y, engage + delay, window)
        at_end = oscillation_amplitude(t, y, float(t[-1]) + self.dt - window, window)
        return {
            "signal": signal,
            "window_s": window,
            "delay_s": delay,
            "amplitude_before_engage": before,
            "amplitude_after_engage": after,
            "amplitude_at_end": at_end,
            "reduction": before / after if after > 0.0 else None,
        }

    def per_surface(self) -> dict:
        """Per surface: peak deflection, command and rate, and when its own command moved at its rate limit or sat at
        its position limit (degrees; intervals as in :meth:`summary`)."""
        t, out = self.t, {}
        rate = np.abs(self.command_rate) >= self.rate_limit * (1.0 - LIMIT_TOLERANCE)
        sat = np.abs(self.surface_command) >= self.position_limit * (1.0 - LIMIT_TOLERANCE)
        for i, name in enumerate(self.surfaces):
            out[name] = {
                "peak_deflection_deg": math.degrees(float(np.max(np.abs(self.surface_position[:, i])))),
                "peak_command_deg": math.degrees(float(np.max(np.abs(self.surface_command[:, i])))),
                "peak_rate_deg_s": math.degrees(float(np.max(np.abs(self.surface_rate[:, i])))),
                "rate_limit_active_s": active_interval(t, rate[:, i]),
                "rate_limit_active_duration_s": float(np.count_nonzero(rate[:, i]) * self.dt),
                "saturation_active_s": active_interval(t, sat[:, i]),
                "saturation_active_duration_s": float(np.count_nonzero(sat[:, i]) * self.dt),
                "position_limit_deg": math.degrees(float(self.position_limit[i])),
                "rate_limit_deg_s": math.degrees(float(self.rate_limit[i])),
            }
        return out

    def summary(self) -> dict:
        """Numbers of Figs. 13-15: peak deflection, when the limits were active, RMS before/after engage."""
        t = self.t
        engage = self.engage_time if self.engage_time is not None else 0.0
        before, after = t < engage, t >= engage

        def rms(x: np.ndarray, mask: np.ndarray):
            return float(np.sqrt(np.mean(x[mask] ** 2))) if np.any(mask) else None

        rate, sat = self.rate_limit_active(), self.saturation_active()
        return {
            "engage_time_s": self.engage_time,
            "t_end_s": float(t[-1]) if t.size else 0.0,
            "peak_deflection_deg": math.degrees(float(np.max(np.abs(self.surface_position)))),
            "peak_command_deg": math.degrees(float(np.max(np.abs(self.surface_command)))),
            "peak_rate_deg_s": math.degrees(float(np.max(np.abs(self.surface_rate)))),
            "rate_limit_active_s": active_interval(t, rate),
            "rate_limit_active_duration_s": float(np.count_nonzero(rate) * self.dt),
            "saturation_active_s": active_interval(t, sat),
            "saturation_active_duration_s": float(np.count_nonzero(sat) * self.dt),
            "fault": self.fault,
            "outputs": {
                name: {"rms_before_engage": rms(self.outputs[:, i], before), "rms_after_engage": rms(self.outputs[:, i], after)}
                for i, name in enumerate(self.output_names)
            },
        }


def active_interval(t: np.ndarray, active: np.ndarray) -> list[float] | None:
    """[first, last] time at which ``active`` holds, or None."""
    idx = np.flatnonzero(active)
    return None if idx.size == 0 else [float(t[idx[0]]), float(t[idx[-1]])]


def n_samples(t_end: float, dt: float) -> int:
    """Samples t_k = k dt for 0 <= t_k <= t_end."""
    if not (math.isfinite(t_end) and t_end > 0.0):
        raise ConfigError(f"expected a positive end time in s, got {t_end}", field="--t-end")
    return int(math.floor(t_end / dt + 1e-9)) + 1


def simulate(
    system, fcs: DiscreteFcs, *, t_end: float, q0: np.ndarray, references: np.ndarray | None = None, outputs: tuple[str, ...] | None = None
) -> SimulationResult:
    """Reference closed loop of the ROM ``system`` (an AeroelasticSystem) with ``fcs`` (module docstring).

    ``outputs``: the IMU signals to record (default all of them; the FCS's sensors are read from
    the plant whatever is recorded). ``references``: (n_t, n_r) samples of r, zeros when None.
    """
    names = tuple(system.rom.output_names if outputs is None else outputs)
    N, G, C, D = plant_matrices(system, fcs.surfaces, names + fcs.sensors)
    Ad, Bd = zoh(N, G, fcs.dt)
    n_t, n_out = n_samples(t_end, fcs.dt), len(names)
    r = np.zeros((n_t, fcs.n_r)) if references is None else np.asarray(references, dtype=float)
    runtime = ReferenceFcs(fcs)
    q = np.asarray(q0, dtype=float).copy()
    u = np.zeros(fcs.n_u)
    rec_y, rec_u, rec_cmd = np.empty((n_t, n_out)), np.empty((n_t, fcs.n_u)), np.empty((n_t, fcs.n_u))
    for k in range(n_t):
        y = C @ q + D @ u  # plant output at t_k, with the hinge moment held over [t_k, t_k+1)
        u_next = runtime.step(y[n_out:], r[k])  # FCS at t_k, applied from t_k+1
        rec_y[k], rec_u[k], rec_cmd[k] = y[:n_out], u_next, runtime.delta_rl
        q = Ad @ q + Bd @ u
        u = u_next
    return SimulationResult(
        dt=fcs.dt,
        output_names=names,
        surfaces=fcs.surfaces,
        outputs=rec_y,
        fcs_output=rec_u,
        surface_command=rec_cmd,
        final_state=q,
        hinge_stiffness=fcs.hinge_stiffness,
        position_limit=fcs.position_limit,
        rate_limit=fcs.rate_limit,
        engage_time=None if fcs.engage_step is None else fcs.engage_step * fcs.dt,
        fault=runtime.fault,
    )


def oscillation_amplitude(t: np.ndarray, y: np.ndarray, start: float, window: float) -> float:
    """Half the peak-to-peak of ``y`` over start <= t < start + window: the amplitude of an oscillation
    about any mean: the oscillation amplitude the simulation and the flight test report."""
    mask = (t >= start - 1e-12) & (t < start + window - 1e-12)
    if not np.any(mask):
        raise ValueError(f"no samples in [{start}, {start + window}) s")
    segment = y[mask]
    return 0.5 * float(segment.max() - segment.min())
