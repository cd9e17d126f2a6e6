"""Coupled nonlinear time step on the Goland wing, asefcs against SHARPy's nonlinear time-domain solver.

Wall time per coupled time step, UVLM and geometrically nonlinear structure
sub-iterated to a tolerance, side by side in one run on the same two cores and discretisation.

* asefcs: ``examples/goland_aero.toml`` with ``[fom] dynamics = "nonlinear"`` (the corotational
  FEM of the half span, 120 reduced DOFs, generalised-alpha with modified Newton, mirrored lattice of
  16 chordwise x 32 spanwise panels over the full span, wake 10 chords = 160 rows), alpha = 1 deg,
  U = 150 m/s, rho = 1.02 kg/m^3; sub-iterations to a relative change of the nodal loads of 1e-5
  (Aitken relaxation, at most 20). Start: the static aeroelastic equilibrium (full steady wake) plus
  1 cm in the torsion mode. Rows for the file's structural sub-steps per UVLM step and for one
  (SHARPy's setting). Time per step from runs of 1 and ``--steps`` steps (the static start, paid
  by both, cancels), the best of ``--repeat``.
* SHARPy (PyPI ``ic-sharpy`` in its own virtual environment, ``SHARPY_PYTHON`` or
  ``/tmp/sharpy-venv/bin/python``): its Goland template (``cases.templates.flying_wings.Goland``:
  same lattice, 16 x 32 panels over the full span of the beam clamped at mid-span, wake 160 rows)
  run by ``DynamicCoupled`` with ``NonLinearDynamicPrescribedStep`` (its geometrically nonlinear
  beam, Newmark) and ``StepUvlm`` on 2 cores; FSI iterations to ``fsi_tolerance`` = 1e-5 on the
  relative change of the structural displacements and velocities (its own criterion; at most 20),
  with the template's dynamic relaxation. Start: undeformed at alpha = 1 deg (its wake is full
  length from the first step, without circulation). Time of the ``DynamicCoupled`` time loop alone.

Both columns give the sub-iterations (FSI passes) per step, so the ratio per pass is printed too.

    python benchmarks/bench_fom_coupled.py [--steps 21] [--sharpy-steps 4] [--repeat 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np
from machine import machine_line, uptime
from sharpy_goland import sharpy_goland, sharpy_python

from asefcs.fom import FullOrderModel, flow_condition, load_config, run_fom

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SPEED, RHO, ALPHA_DEG, WAKE_CHORDS, TOLERANCE, MAX_PASSES = 150.0, 1.02, 1.0, 10.0, 1e-5, 20


def asefcs_step(substeps: int | None, steps: int, repeat: int) -> tuple[float, float, float, int]:
    """(wall and CPU seconds per coupled step, sub-iterations per step, structural sub-steps) of the
    nonlinear Goland FOM: each ``run_fom`` call pays the static start once, so a step costs
    (t(steps) − t(1)) / (steps − 1), the best of ``repeat`` pairs of runs on one model (CPU: user +
    system of the process, the kernel's threads included)."""
    config = dataclasses.replace(
        load_config(EXAMPLES / "goland_aero.toml"),
        dynamics="nonlinear",
        wake_chords=WAKE_CHORDS,
        tolerance=TOLERANCE,
        max_iterations=MAX_PASSES,
    )
    if substeps is not None:
        config = dataclasses.replace(config, structural_substeps=substeps)
    model = FullOrderModel(config, flow_condition(config, speed=SPEED, rho=RHO, alpha=np.radians(ALPHA_DEG)))

    def timed(n: int):
        t0, c0 = time.perf_counter(), time.process_time()
        run = run_fom(model, t_end=n * model.dt, ic_mode=2, ic_amplitude=0.01)
        return time.perf_counter() - t0, time.process_time() - c0, run

    best = (np.inf, np.inf, 0.0)
    for _ in range(repeat):
        (one, one_cpu, _), (many, many_cpu, run) = timed(1), timed(steps)
        per = (many - one) / (steps - 1)
        if per < best[0]:
            best = (per, (many_cpu - one_cpu) / (steps - 1), float(np.mean(run.series["iterations"][1:])))
    return best[0], best[1], best[2], config.structural_substeps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=21, help="asefcs coupled steps per timed run (at least 2)")
    parser.add_argument("--sharpy-steps", type=int, default=4, help="SHARPy time steps (one run)")
    parser.add_argument("--repeat", type=int, default=2, help="asefcs runs (best taken)")
    args = parser.parse_args(argv)
    python = sharpy_python()
    rows = []
    for substeps in (None, 1):
        wall, cpu, passes, n = asefcs_step(substeps, args.steps, args.repeat)
        rows.append((f"asefcs, nonlinear FEM, {n} structural step{'s' if n > 1 else ''} per UVLM step", wall, cpu, passes))
    if Path(python).exists():
        peer_step = sharpy_goland(
            python,
            wake=WAKE_CHORDS,
            steps=args.sharpy_steps,
            speed=SPEED,
            alpha_deg=ALPHA_DEG,
            rho=RHO,
            fsi_passes=MAX_PASSES,
            fsi_tolerance=TOLERANCE,
            relaxation=True,
        )
        peer = (
            f"SHARPy DynamicCoupled ({peer_step.structural_solver} + StepUvlm, 2 cores)",
            peer_step.seconds,
            peer_step.cpu,
            peer_step.passes,
        )
    else:
        peer = (f"SHARPy: not measured ({python} missing)", float("nan"), float("nan"), float("nan"))
    print(machine_line() + "\n")
    print(
        f"Goland wing, 16 x 32 panels, wake {WAKE_CHORDS:g} chords (160 rows), U = {SPEED:g} m/s, alpha = {ALPHA_DEG:g} deg, "
        f"rho = {RHO} kg/m^3; sub-iteration tolerance {TOLERANCE:g} (asefcs: nodal loads; SHARPy: q and q-dot), at most "
        f"{MAX_PASSES}; asefcs best of {args.repeat} x {args.steps} steps (static start subtracted), "
        f"SHARPy one run of {args.sharpy_steps} steps ({os.cpu_count()} CPUs).\n"
    )
    print(
        "| solver | ms/step, wall / CPU | sub-iterations/step | ms/sub-iteration, wall | SHARPy / this, per step: wall (CPU) "
        "| per sub-iteration: wall (CPU) |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for name, wall, cpu, passes in [*rows, peer]:
        ok = np.isfinite(peer[1])
        per_step = f"{peer[1] / wall:.1f}x ({peer[2] / cpu:.1f}x)" if ok else ""
        per_pass = f"{(peer[1] / peer[3]) / (wall / passes):.1f}x ({(peer[2] / peer[3]) / (cpu / passes):.1f}x)" if ok else ""
        print(f"| {name} | {1e3 * wall:.1f} / {1e3 * cpu:.1f} | {passes:.2f} | {1e3 * wall / passes:.1f} | {per_step} | {per_pass} |")
    print(f"\nuptime after: `{uptime()}`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
