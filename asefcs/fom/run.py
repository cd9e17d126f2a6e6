"""Time-domain runs of the full-order model with the FCS in the loop (the paper's Sec. V, Figs. 16-21).

:func:`run_fom` solves the static aeroelastic equilibrium, deflects the structure in a chosen mode
(the paper starts from the fourth mode shape), then steps the coupled model. Every step it reads
the 48 IMU signals, calls the FCS with the selected ones and the external input r(t), and applies
the returned hinge moments over the next step (one-step delay: u_n acts on [t_{n+1}, t_{n+2})).
An FCS whose sample time differs from the FOM step runs on its own clock: at step n every sample m
with m dt_fcs <= t_n is taken, on the signals of t_n, and the last output is held.
A run without FCS is the same call with ``fcs=None``. Results go to HDF5 (:mod:`.output`),
checkpoints every N steps (:mod:`.checkpoint`); a NaN or a runaway stops the run with
:class:`FomDivergedError`, keeping the last good checkpoint.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, KernelError, RunFailure
from ..fileio import file_sha256, jsonable
from ..inputs import unknown_name
from .checkpoint import checkpoint_path, load_checkpoint, save_checkpoint
from .fcslink import FcsLink, wiring
from .model import FullOrderModel
from .output import SERIES, RunRecord, read_run

#: A run's ``on_step`` hears of its progress every this many steps.
REPORT_EVERY = 50


class FomDivergedError(RunFailure):
    """The run produced a NaN or grew past the runaway limit; the message says where and which checkpoint is kept."""


@dataclass
class FomRun:
    """A finished run: the series of :mod:`.output` (``t``, ``sensors``, ...) and where they were written."""

    series: dict
    sensor_names: tuple[str, ...]
    input_names: tuple[str, ...]
    dt: float
    out: Path | None
    steps_per_second: float

    def signal(self, name: str) -> np.ndarray:
        if name not in self.sensor_names:
            raise ConfigError(unknown_name("signal", name, self.sensor_names), field="signal")
        return self.series["sensors"][:, self.sensor_names.index(name)]


class Progress:
    """A one-line progress bar on stderr: step, simulated time, steps/s, time to go."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled = total, enabled
        self.t0 = self.last = time.perf_counter()
        self.first: int | None = None

    def update(self, n: int, t: float, force: bool = False) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first, self.t0 = n, now
        if not self.enabled or (now - self.last < 0.5 and not force):
            return
        self.last = now
        rate = (n - self.first) / max(now - self.t0, 1e-9)
        eta = (self.total - n) / rate if rate > 0 else float("inf")
        sys.stderr.write(f"\r[fom] step {n}/{self.total}  t = {t:.4f} s  {rate:.1f} steps/s  {eta:.0f} s to go ")
        if force:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _references(references, n_r: int) -> Callable[[float], np.ndarray]:
    if references is None:
        return lambda t: np.zeros(n_r)
    return lambda t: np.asarray(references(t), dtype=float).reshape(n_r)


def _fingerprint(model: FullOrderModel, fcs: FcsLink | None, ic: tuple) -> str:
    """SHA-256 of what a resumed run must share with the interrupted one: the FOM file's parsed content, the bytes of
    its structural file, the flow, the step, the FCS's design hash and signals, the initial condition."""
    f = model.flow
    config = {k: v for k, v in dataclasses.asdict(model.config).items() if k not in ("source", "structure")}
    key = {
        "config": jsonable(config),
        "structure": file_sha256(model.config.structure),
        "flow": [f.speed, f.alpha, f.rho, f.mach],
        "dt": model.dt,
        "modes": model.n_modes,
        "dynamics": model.config.dynamics,
        "structural_substeps": model.config.structural_substeps,
        "aero": model.config.aero_model,
        "tsd": repr(model.config.tsd) if model.transonic else None,
        "fcs": None if fcs is None else [fcs.name, fcs.sensors, fcs.surfaces, fcs.dt, fcs.digest],
        "ic": list(ic),
    }
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()


def run_fom(
    model: FullOrderModel,
    *,
    t_end: float,
    fcs: FcsLink | None = None,
    references: Callable[[float], np.ndarray] | None = None,
    ic_mode: int | None = None,
    ic_amplitude: float = 0.0,
    out: str | Path | None = None,
    checkpoint_every: int = 0,
    snapshot_every: int = 0,
    resume: bool = False,
    progress: bool = False,
    runaway_limit: float | None = None,
    static_start: bool = True,
    on_step: Callable[[int, int], None] | None = None,
) -> FomRun:
    """Run ``model`` from 0 to ``t_end`` (s); see the module docs. ``ic_amplitude``: the largest nodal
    translation (m) of mode ``ic_mode`` (1-based) added to the equilibrium. ``runaway_limit``: the
    largest lattice displacement (m) allowed, default a quarter of the largest semi-span. ``on_step(n, n_steps)``
    is told the steps done every :data:`REPORT_EVERY` steps and at the end (a progress bar of the caller's)."""
    dt = model.dt
    n_steps = int(round(t_end / dt))
    if not (math.isfinite(t_end) and n_steps >= 1):
        raise ConfigError(f"expected t_end of at least one time step ({dt:.3g} s), got {t_end}", field="--t-end")
    _check_counts(checkpoint_every=checkpoint_every, snapshot_every=snapshot_every)
    if (checkpoint_every or resume) and out is None:
        raise ConfigError("checkpoints need an output file", field="--out")
    n_i = len(model.input_names)
    limit = runaway_limit if runaway_limit is not None else 0.25 * max(s.wing.semi_span for s in model.config.surfaces)
    sel, drive = (None, None) if fcs is None else wiring(fcs, model.sensor_names, model.input_names)
    every_step = fcs is None or fcs.dt is None or abs(fcs.dt - dt) <= 0.01 * dt
    r_of = _references(references, 0 if fcs is None else fcs.n_r)
    ic = (ic_mode, float(ic_amplitude), bool(static_start))
    fingerprint = _fingerprint(model, fcs, ic)
    ckpt = None if out is None else checkpoint_path(out)
    k = model.kernel
    hold = np.zeros(n_i)
    sample = 0
    if resume:
        c = load_checkpoint(ckpt, fingerprint)
        if fcs is not None and fcs.set_state is None:
            raise ConfigError("a Python-callable FCS has no state to resume", field="--resume")
        d0, history = c["d0"], list(c["history"])
        k.start(d0.tolist(), [0.0] * model.n_coordinates, [0.0] * n_i)
        try:
            for record in history:
                k.replay_step(record.tolist())
        except KernelError as exc:
            raise ConfigError(f"its steps cannot be replayed on this model ({exc})", file=str(ckpt), field="--resume") from None
        start = int(c["step"])
        try:
            k.restore(
                d=c["q"].tolist(),
                v=c["qdot"].tolist(),
                a=c["qddot"].tolist(),
                f_aero=c["f_aero"].tolist(),
                f_prev=c["f_prev"].tolist(),
                hinge=c["hinge_last"].tolist(),
                step=start,
            )
            k.set_aero_state(c["aero_state"])
        except KernelError as exc:
            raise ConfigError(str(exc), file=str(ckpt), field="--resume") from None
        hold, sample = c["hold"].copy(), int(c["sample"])
        if fcs is not None:
            fcs.set_state(c["fcs_state"])
        run_id = str(c["run_id"])
        record = RunRecord(out, _widths(model), {}, model.lattice.reference_points.shape[0], resume_rows=start + 1, run_id=run_id)
    else:
        d_eq = np.array(model.static(tolerance=1e-10)["coordinates"]) if static_start else np.zeros(model.n_coordinates)
        d0 = model.initial_coordinates(d_eq, ic_mode, ic_amplitude, static_start)
        k.start(d0.tolist(), [0.0] * model.n_coordinates, [0.0] * n_i)
        start, history = 0, []
        run_id = uuid.uuid4().hex
        if ckpt is not None:
            # A new run supersedes the checkpoint of an earlier run into the same file.
            ckpt.unlink(missing_ok=True)
        attrs = {
            "run_id": run_id,
            "sensor_names": list(model.sensor_names),
            "input_names": list(model.input_names),
            "dt": dt,
            "speed": model.flow.speed,
            "rho": model.flow.rho,
            "mach": model.flow.mach,
            "alpha": model.flow.alpha,
            "config": str(model.config.source),
            "fcs": "none" if fcs is None else fcs.name,
            "ic_mode": -1 if ic_mode is None else ic_mode,
            "ic_amplitude": float(ic_amplitude),
        }
        record = RunRecord(out, _widths(model), attrs, model.lattice.reference_points.shape[0]) if out is not None else None
        memory = {key: [] for key in SERIES}
    rows = record.rows if record is not None else memory
    bar = Progress(n_steps, progress)
    last_good = None if not resume else start

    def add_row(n: int, it: int, res: float, s: dict, y: np.ndarray) -> None:
        force, _ = k.total_loads()
        phi, phi_dot = model.deflections(s)
        for key, value in (
            ("t", n * dt),
            ("sensors", y),
            ("deflection", phi),
            ("deflection_rate", phi_dot),
            ("hinge_moment", hold.copy()),
            ("modal_d", s["d"]),
            ("modal_v", s["v"]),
            ("lift", float(np.dot(force, model.flow.lift_direction))),
            ("iterations", it),
            ("residual", res),
        ):
            rows[key].append(value)
        if record is not None and snapshot_every and n % snapshot_every == 0:
            record.snapshot(n * dt, k.zeta())

    y = k.sensors()
    if not resume:
        add_row(0, 0, 0.0, k.state(), y)
    t_wall = time.perf_counter()
    for n in range(start, n_steps):
        pending = hold
        if fcs is not None:
            # The FCS's own clock: every sample m with m dt_fcs <= t_n runs now on the signals of t_n (y).
            due = 1 if every_step else 0
            while not every_step and sample * fcs.dt <= n * dt + 1e-9 * dt:
                due, sample = due + 1, sample + 1
            if due:
                for _ in range(due):
                    u = fcs.step(y[sel], r_of(n * dt))
                sample += 1 if every_step else 0
                pending = np.zeros(n_i)
                pending[drive] = u
        hinge_last = hold
        try:
            it, res, _ = k.step(hold.tolist())
        except KernelError as exc:
            _stop(record, n, dt, str(exc), ckpt, last_good)
        hold = np.array(pending, dtype=float)
        s = k.state()
        y = k.sensors()
        history.append(s["replay"])
        if not np.all(np.isfinite(y)) or k.max_displacement > limit:
            reason = f"lattice displacement {k.max_displacement:.3g} m exceeds the runaway limit {limit:.3g} m"
            _stop(record, n + 1, dt, reason, ckpt, last_good)
        add_row(n + 1, it, res, s, y)
        bar.update(n + 1, (n + 1) * dt)
        if on_step is not None and ((n + 1) % REPORT_EVERY == 0 or n + 1 == n_steps):
            on_step(n + 1, n_steps)
        if checkpoint_every and (n + 1) % checkpoint_every == 0:
            record.flush()
            save_checkpoint(
                ckpt,
                fingerprint=fingerprint,
                run_id=run_id,
                step=n + 1,
                d0=d0,
                history=np.array(history),
                q=s["q"],
                qdot=s["qdot"],
                qddot=s["qddot"],
                f_aero=s["f_aero"],
                f_prev=s["f_prev"],
                hinge_last=hinge_last,
                hold=hold,
                sample=sample,
                aero_state=k.aero_state(),
                fcs_state=np.zeros(0) if fcs is None or fcs.get_state is None else fcs.get_state(),
            )
            last_good = n + 1
    rate = (n_steps - start) / max(time.perf_counter() - t_wall, 1e-9)
    bar.update(n_steps, n_steps * dt, force=True)
    if record is not None:
        record.flush()
        series = {key: v for key, v in read_run(out).items() if key in SERIES}
    else:
        series = {key: np.asarray(v) for key, v in memory.items()}
    return FomRun(series, model.sensor_names, model.input_names, dt, None if out is None else Path(out), rate)


def _check_counts(**counts) -> None:
    for name, value in counts.items():
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"expected a non-negative number of steps (0: never), got {value!r}", field="--" + name.replace("_", "-"))


def _widths(model: FullOrderModel) -> dict[str, int]:
    n_i = len(model.input_names)
    return {
        "sensors": len(model.sensor_names),
        "deflection": n_i,
        "deflection_rate": n_i,
        "hinge_moment": n_i,
        "modal_d": model.n_modes,
        "modal_v": model.n_modes,
    }


def _stop(record, n: int, dt: float, reason: str, ckpt, last_good) -> None:
    if record is not None:
        record.flush()
    kept = f"; the last good checkpoint is {ckpt} (step {last_good})" if last_good is not None else "; no checkpoint was written"
    raise FomDivergedError(f"run stopped at step {n} (t = {n * dt:.4f} s): {reason}{kept}")
