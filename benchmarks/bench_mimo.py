"""The multi-model MIMO design (docs/mimo.md) beside its peer, full-order H∞ and balanced reduction, on the same plants.

Both sides take the fighter's loop plant of :mod:`asefcs.design.mimo` (differential aileron and differential flap to
``nose.ay`` and ``wingtip_left.az-wingtip_right.az``, seventh-order actuators, the delay of a 2.02 ms sampled loop)
and are judged by the same exact check (:func:`asefcs.design.mimocheck.evaluate`) at 0, 5,000, 10,000, 15,000 and
20,000 ft.

* **Structured tuning** (:func:`asefcs.design.mimodesign.design_mimo`): one 10-state compensator designed at 0,
  10,000 and 20,000 ft at once. Its timer covers all of ``design_mimo``: the plants, the seed, the tuning and the exact
  check of its candidates.
* **Peer**: modal-damping mixed sensitivity after Theis, Pfifer & Seiler (J. Guid. Control Dyn. 2020) by
  python-control's ``hinfsyn`` (slycot SB10AD), then ``balred`` (slycot AB09AD/AB09MD) to 10 states. The generalised
  plant at 10,000 ft: the loop plant in real modal form without its modes faster than 15 times the fastest
  aeroelastic one (:func:`asefcs.design.mimo.modal_design_plant`, P(jω) unchanged to 6e-8) and without the modes the
  mixes cannot move or the signals cannot see (residue below 1e-9 of the largest); each mode's states scaled so that
  its input and output couplings have equal norms, each signal per unit of its noise (without this scaling SB10AD's
  Riccati equations are singular to 1e-16 and its γ is wrong by a factor 200). Exogenous inputs: a disturbance into
  each aeroelastic mode (the imaginary part of its eigenvector, times ω) and sensor noise; performance outputs: each
  mode's real coordinate weighted by 2 ζ_k (and a disturbance d_c added to the commands, weighted by δ, which excites every mode the surfaces move, so
  that none can stay lightly damped unseen from z), so that the weighted modal peak is about ζ_k/ζ (ζ_k the open-loop damping
  for a mode that is not a target, β times its damping target for a target mode: γ ≈ 1 then asks β times the target
  and forbids a loss, its peak staying at the open-loop one), and ρ times the commands. hinfsyn has no multi-model form: the peer is designed at the middle altitude and checked at all five.
  Its timer covers building the generalised plant, ``hinfsyn`` and ``balred`` of each weight tried; the weights
  (β, ρ) are chosen by the same shortfall over the three design altitudes that the tuning's candidates are.

``python benchmarks/bench_mimo.py [ROM.npz] [-o BENCH.md]``: without ROM.npz the quick demo's ROM is built first
(``asefcs run`` of asefcs/data/demo.toml --quick, its stages up to the ROM, about a minute, not timed).
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

import control
import numpy as np
from machine import machine_line, uptime
from threadpoolctl import threadpool_limits

from asefcs.cli import main as asefcs_main
from asefcs.design.mimo import MimoPlant, modal_design_plant
from asefcs.design.mimocheck import MimoReport, MimoRequirements, evaluate
from asefcs.design.mimodesign import MimoRequest, design_mimo, plants_of, requirements_of
from asefcs.rom.file import load_rom

ROOT = Path(__file__).resolve().parents[1]

FT = 0.3048
DESIGN_ALTITUDES_FT = (0.0, 10000.0, 20000.0)
CHECK_ALTITUDES_FT = (0.0, 5000.0, 10000.0, 15000.0, 20000.0)
REQUEST = MimoRequest(
    inputs=("ail_left-ail_right", "flap_left-flap_right"),
    outputs=("nose.ay", "wingtip_left.az-wingtip_right.az"),
    targets=((11, 0.03), (8, 0.01)),
    altitudes=tuple(a * FT for a in (10000.0, 0.0, 20000.0)),
    sample_time=2.02e-3,
)
#: (β, ρ, δ) tried for the peer: target weight scale, command weight, command-disturbance weight.
PEER_WEIGHTS = ((3.0, 0.3, 0.03), (6.0, 0.3, 0.03), (6.0, 0.1, 0.03))
ORDER = 10


def quick_rom(base: Path) -> Path:
    """The quick demo's ROM, built by ``asefcs run`` under ``base``."""
    demo = (ROOT / "asefcs" / "data" / "demo.toml").read_text(encoding="utf-8")
    stages = next(line for line in demo.splitlines() if line.startswith("stages = "))
    config = base / "rom.toml"
    config.write_text(demo.replace(stages, 'stages = ["fom", "rombuild", "rom"]'), encoding="utf-8")
    if asefcs_main(["run", str(config), "--quick", "--out", str(base / "out")]) != 0:
        raise SystemExit("building the quick demo's ROM failed")
    (path,) = (base / "out" / "cache" / "rom").glob("*/rom.npz")
    return path


def cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def generalised_plant(plant: MimoPlant, requirements: MimoRequirements, beta: float, rho: float, delta: float):
    """(the generalised plant of the module docstring, the scaling of the signals): inputs [d (n_m), n (n_y), d_c (n_u),
    c (n_u)], outputs [z (n_m), ρ c (n_u), y / noise (n_y)]."""
    (A, B, C, D), coordinates, _ = modal_design_plant(plant)
    noise = np.median(np.linalg.norm(plant.response(plant.frequency_grid(points=250)), axis=2), axis=0)
    C, D = C / noise[:, None], D / noise[:, None]
    n = A.shape[0]
    blocks, i = [], 0
    while i < n:
        size = 2 if i + 1 < n and A[i, i + 1] != 0.0 else 1
        blocks.append(slice(i, i + size))
        i += size
    couple = [np.linalg.norm(C[:, b]) * np.linalg.norm(B[b]) for b in blocks]
    scale = np.ones(n)
    for b, c in zip(blocks, couple):
        if c > 0.0:
            scale[b] = np.sqrt(np.linalg.norm(C[:, b]) / np.linalg.norm(B[b]))
    keep = np.concatenate([np.arange(n)[b] for b, c in zip(blocks, couple) if c > 1e-9 * max(couple)])
    targets = {plant.mode_by_structure(name).index - 1: zeta for name, zeta in requirements.targets}
    modes = plant.open_loop.aeroelastic_modes
    Bd, Cz = np.zeros((n, len(modes))), np.zeros((len(modes), n))
    for k, (first, second) in enumerate(coordinates):
        if first == second:
            continue
        Bd[second, k] = abs(A[first, second]) * scale[second]
        Cz[k, first] = 2.0 * (beta * targets[k] if k in targets else modes[k].damping) / scale[first]
    used = [k for k in range(len(modes)) if np.any(Bd[keep, k])]
    A, B, C = A[np.ix_(keep, keep)], (B * scale[:, None])[keep], (C / scale[None, :])[:, keep]
    Bd, Cz = Bd[keep][:, used], Cz[used][:, keep]
    n_z, n_y, n_u = len(used), C.shape[0], B.shape[1]
    B_all = np.hstack([Bd, np.zeros((A.shape[0], n_y)), delta * B, B])
    C_all = np.vstack([Cz, np.zeros((n_u, A.shape[0])), C])
    D_all = np.block(
        [
            [np.zeros((n_z, n_z + n_y + 2 * n_u))],
            [np.zeros((n_u, n_z + n_y + n_u)), rho * np.eye(n_u)],
            [np.zeros((n_y, n_z)), np.eye(n_y), delta * D, D],
        ]
    )
    return control.ss(A, B_all, C_all, D_all), noise


def peer(plant: MimoPlant, requirements: MimoRequirements, beta: float, rho: float, delta: float):
    """(the compensator reduced to :data:`ORDER` states, the full-order one, γ), both in the loop's convention c = K(−y)."""
    generalised, noise = generalised_plant(plant, requirements, beta, rho, delta)
    K, _, gamma, _ = control.hinfsyn(generalised, plant.n_y, plant.n_u)
    reduced = control.balred(K, min(ORDER, K.nstates))

    def ours(k):  # hinfsyn closes u = K y (positive feedback) on the scaled signals y / noise
        return control.ss(k.A, k.B / noise[None, :], -k.C, -k.D / noise[None, :])

    return ours(reduced), ours(K), float(gamma)


def rows(report: MimoReport) -> list[str]:
    out = []
    for p in report.points:
        req = p.requirements
        zeta = [t["damping_closed"] for t in req["targets"].values()]
        gm = min((m.gain_margin_db for m in p.loop_margins if m.gain_margin_db is not None), default=float("inf"))
        pm = min((m.phase_margin_deg for m in p.loop_margins if m.phase_margin_deg is not None), default=float("inf"))
        out.append(
            f"{p.plant.condition.altitude / FT:,.0f} ft | {zeta[0]:.4f} | {zeta[1]:.4f} | {req['worst_loss']:.1e} ({req['worst_loss_mode']}) / "
            f"{req['worst_loss_allowed']:.0e} | {gm:.1f} | {pm:.1f} | {p.disk.alpha:.3f} ({p.disk.frequency_rad_s / (2 * np.pi):.1f}) | "
            f"{'yes' if p.stable else 'no'} | {'yes' if req['met'] else 'no'}"
        )
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rom", nargs="?")
    parser.add_argument("-o", "--out", type=Path)
    args = parser.parse_args()
    if args.rom is None:
        with tempfile.TemporaryDirectory() as base:
            rom = load_rom(quick_rom(Path(base)))
    else:
        rom = load_rom(args.rom)
    lines = [machine_line(), f"`uptime` before: {uptime()}", ""]
    wall, cpu = time.perf_counter(), cpu_seconds()
    outcome = design_mimo(rom, REQUEST)
    ours = (time.perf_counter() - wall, cpu_seconds() - cpu)
    with threadpool_limits(limits=1, user_api="blas"):
        checks = plants_of(rom, MimoRequest(**{**REQUEST.__dict__, "altitudes": tuple(a * FT for a in CHECK_ALTITUDES_FT)}))
        design_points = [p for p in checks if round(p.condition.altitude / FT) in DESIGN_ALTITUDES_FT]
        middle = next(p for p in checks if round(p.condition.altitude / FT) == 10000)
        requirements = requirements_of(middle, REQUEST)
        report_ours = evaluate(checks, outcome.compensator, requirements)
        tried, best = [], None
        wall, cpu = time.perf_counter(), cpu_seconds()
        for beta, rho, delta in PEER_WEIGHTS:
            w0, c0 = time.perf_counter(), cpu_seconds()
            compensator, full, gamma = peer(middle, requirements, beta, rho, delta)
            seconds = (time.perf_counter() - w0, cpu_seconds() - c0)
            shortfall = evaluate(design_points, compensator, requirements).shortfall()
            tried.append((beta, rho, delta, full.nstates, gamma, shortfall, seconds))
            if best is None or shortfall < best[1]:
                best = (compensator, shortfall, (beta, rho, delta), full)
        peer_seconds = (time.perf_counter() - wall, cpu_seconds() - cpu)
        report_peer = evaluate(checks, best[0], requirements)
        report_full = evaluate(checks, best[3], requirements)
    header = "altitude | mode 11 ζ | mode 8 ζ | worst loss (mode) / allowed | GM dB | PM deg | disk α (Hz) | stable | all met"
    rule = "|".join(["---"] * 9)
    lines += [
        f"Structured multi-model tuning, {outcome.compensator.nstates} states, designed at 0, 10,000 and 20,000 ft: "
        f"{ours[0]:.1f} s wall, {ours[1]:.1f} s CPU (all of `design_mimo`); every requirement at all five: "
        f"{'yes' if report_ours.met else 'no'}.",
        "",
        f"| {header} |",
        f"|{rule}|",
        *[f"| {r} |" for r in rows(report_ours)],
        "",
        f"Full-order H∞ (hinfsyn) + balred to {ORDER} states, designed at 10,000 ft, the best of {len(tried)} weights "
        f"(β, ρ, δ = {', '.join(f'{v:g}' for v in best[2])}): {peer_seconds[0]:.1f} s wall, {peer_seconds[1]:.1f} s CPU for all {len(tried)} "
        f"(generalised plant, hinfsyn, balred each); every requirement at all five: {'yes' if report_peer.met else 'no'}.",
        "",
        f"| {header} |",
        f"|{rule}|",
        *[f"| {r} |" for r in rows(report_peer)],
        "",
        f"The same H∞ compensator before reduction ({best[3].nstates} states): every requirement at all five: "
        f"{'yes' if report_full.met else 'no'}.",
        "",
        f"| {header} |",
        f"|{rule}|",
        *[f"| {r} |" for r in rows(report_full)],
        "",
        "| β | ρ | δ | full order | γ | shortfall at the design altitudes | wall s | CPU s |",
        "|---|---|---|---|---|---|---|---|",
        *[f"| {b:g} | {r:g} | {d:g} | {n} | {g:.3g} | {s:.3f} | {w:.1f} | {c:.1f} |" for b, r, d, n, g, s, (w, c) in tried],
        "",
        f"Ratio of wall times, peer (all weights) / structured: {peer_seconds[0] / ours[0]:.2f}; per weight: "
        f"{peer_seconds[0] / len(tried) / ours[0]:.2f}. `uptime` after: {uptime()}",
    ]
    text = "\n".join(lines) + "\n"
    if args.out is not None:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
