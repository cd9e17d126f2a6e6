"""``asefcs simulate``: the ROM closed loop with the FCS of a design file (the paper's Figs. 13-15).

The structure starts deflected in the shape of mode K (u_m(0) = amplitude e_k, the structural mode
that aeroelastic mode K of ``asefcs analyze`` comes from), runs open loop until the engage time,
then closed loop, with the design's position saturation and rate limit before the actuator. The
run is made by the Rust kernel (``asefcs.sim.fast``); ``--reference`` runs the plain-Python
reference (``asefcs.sim``) instead. ROM is a ROM file or the word ``example`` (the built-in
example ROM); DESIGN is a design file (``asefcs design -o``). With ``--out`` writes fig13.png
(the design's feedback sensors, e.g. nose lateral acceleration), fig14.png (surface position, deg)
and fig15.png (surface rate, deg/s), the intervals where the rate limit and the saturation were
active shaded, and simulation.npz with every recorded signal.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..errors import ConfigError
from ..units import parse_quantity
from .common import add_condition_arguments, condition_from_args, load_rom_argument, output_dir, print_json

DEFAULT_IC_MODE = 4
DEFAULT_IC_AMPLITUDE = 0.5


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="ROM closed-loop simulation with rate limit and saturation, engaged at a given time (Figs. 13-15)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("rom", metavar="ROM", help="ROM file (.npz or .mat), or 'example' for the built-in example ROM")
    parser.add_argument("design", metavar="DESIGN", help="design file (JSON, docs/fcs.md)")
    add_condition_arguments(parser)
    parser.add_argument("--t-end", default="30", help="end time, e.g. 30 or 30s (default 30 s)")
    parser.add_argument("--engage", help="engage time, e.g. 15s (default: the design's engage_time)")
    parser.add_argument(
        "--ic-mode",
        type=int,
        default=DEFAULT_IC_MODE,
        help=f"aeroelastic mode number K whose shape is the initial deflection (default {DEFAULT_IC_MODE})",
    )
    parser.add_argument(
        "--ic-amplitude",
        type=float,
        default=DEFAULT_IC_AMPLITUDE,
        help=f"initial modal displacement u_m(0) of that mode (mass-normalised; default {DEFAULT_IC_AMPLITUDE}, which on the example ROM gives the rate-limit episode of Fig. 15)",
    )
    parser.add_argument("--reference", action="store_true", help="run the plain-Python reference instead of the Rust kernel")
    parser.add_argument("--out", metavar="DIR", help="write fig13.png, fig14.png, fig15.png and simulation.npz to DIR")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a summary table")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..analysis.modes import open_loop_analysis
    from ..fcs.designfile import load_design
    from ..sim import closedloop as sim
    from ..sim import fast as fastsim
    from ..sim.figures import plot_simulation

    rom = load_rom_argument(None if args.rom == "example" else args.rom)
    fcs = load_design(args.design, rom=rom)
    if args.engage is not None:
        fcs = replace(fcs, engage_time=parse_quantity(args.engage, "time", field="--engage"))
    t_end = parse_quantity(args.t_end, "time", field="--t-end")
    if not math.isfinite(args.ic_amplitude):
        raise ConfigError(f"expected a finite amplitude, got {args.ic_amplitude}", field="--ic-amplitude")
    system = rom.dimensionalise(condition_from_args(args))
    analysis = open_loop_analysis(system)
    if not 1 <= args.ic_mode <= len(analysis.modes):
        raise ConfigError(f"expected a mode number from 1 to {len(analysis.modes)}, got {args.ic_mode}", field="--ic-mode")
    mode = analysis.mode(args.ic_mode)
    if mode.structural_mode is None:
        raise ConfigError(f"mode {args.ic_mode} is a fluid mode, expected an aeroelastic mode", field="--ic-mode")
    out = output_dir(args.out)
    discrete = fcs.discretise()
    q0 = sim.initial_deflection(system, mode.structural_name, args.ic_amplitude)
    engine = sim if args.reference else fastsim
    result = engine.simulate(system, discrete, t_end=t_end, q0=q0)
    summary = result.summary()
    summary.update(
        {
            "design": str(args.design),
            "design_hash": discrete.design_hash,
            "ic_mode": args.ic_mode,
            "ic_structural_mode": mode.structural_name,
            "ic_amplitude": args.ic_amplitude,
            "implementation": "python-reference" if args.reference else "rust-kernel",
        }
    )
    if out is not None:
        summary["figures"] = plot_simulation(result, fcs.sensors, out)
        np.savez(
            out / "simulation.npz",
            t=result.t,
            outputs=result.outputs,
            output_names=np.array(result.output_names),
            surfaces=np.array(result.surfaces),
            surface_position=result.surface_position,
            surface_command=result.surface_command,
            surface_rate=result.surface_rate,
            hinge_moment=result.hinge_moment,
        )
    if args.json:
        print_json(summary)
    else:
        _print_summary(summary, fcs.sensors)
    return 0


def _print_summary(summary: dict, sensors) -> None:
    print(
        f"design {summary['design']} ({summary['implementation']}), initial deflection in mode {summary['ic_mode']} "
        f"({summary['ic_structural_mode']}), engaged at {summary['engage_time_s']} s, until {summary['t_end_s']:g} s"
    )
    print(f"peak surface deflection {summary['peak_deflection_deg']:.3f} deg, peak rate {summary['peak_rate_deg_s']:.1f} deg/s")
    for key, label in (("rate_limit_active_s", "rate limit"), ("saturation_active_s", "saturation")):
        span = summary[key]
        print(f"{label} active: " + ("never" if span is None else f"{span[0]:.3f} s to {span[1]:.3f} s"))
    print("\n| output | RMS before engage | RMS after engage |\n|---|---|---|")
    for name in sensors:
        o = summary["outputs"].get(name)
        if o is not None:
            print(f"| {name} | {_number(o['rms_before_engage'])} | {_number(o['rms_after_engage'])} |")
    for name, path in summary.get("figures", {}).items():
        print(f"{name}: {path}")


def _number(value) -> str:
    return "-" if value is None else f"{value:.6g}"
