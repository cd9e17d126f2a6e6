"""``asefcs verify``: the compiled generated FCS against the Python reference and the kernel (section V.A).

Compiles the design's generated crate (cached by design hash), loads the library into the kernel,
and compares it signal by signal with asefcs.sim's reference FCS and the kernel's own runtime:
open loop (steps, impulses, random and faulted inputs) and, with the ROM, the closed loop of
Figs. 13-15 (initial deflection in a mode shape, engaged at the design's engage time). Passes
when every signal agrees to 1e-12 relative; the exit status is 1 when it does not.
"""

from __future__ import annotations

import argparse

from .common import add_condition_arguments, add_rom_argument, condition_from_args, load_rom_argument, print_json


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "verify",
        help="test the compiled generated FCS against the Python reference and the kernel, open and closed loop",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("design", metavar="DESIGN", help="design file (JSON)")
    add_rom_argument(parser)
    add_condition_arguments(parser)
    parser.add_argument("--t-end", type=float, default=30.0, help="closed-loop run length in s (default 30)")
    parser.add_argument("--ic-mode", default="4", help="mode shape of the initial deflection, number or name (default 4)")
    parser.add_argument("--ic-amplitude", type=float, default=1.0, help="modal amplitude of the initial deflection (default 1)")
    parser.add_argument("--cache-dir", metavar="DIR", help="library cache (default $ASEFCS_CACHE_DIR or ~/.cache/asefcs/fcs)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..codegen.verify import RTOL, verify
    from ..fcs.designfile import load_design

    rom = load_rom_argument(args.rom)
    system = rom.dimensionalise(condition_from_args(args))
    fcs = load_design(args.design, rom=rom)
    mode = int(args.ic_mode) if args.ic_mode.isdigit() else args.ic_mode
    report = verify(
        fcs, system, t_end=args.t_end, ic_mode=mode, ic_amplitude=args.ic_amplitude, cache_dir=args.cache_dir, source=args.design
    )
    if args.json:
        print_json(report.to_dict())
    else:
        print(
            f"design {report.design_hash[:16]}: library {report.library} "
            f"({'cached' if report.cached else f'built in {report.build_seconds:.2f} s'})"
        )
        print(f"{'case':28s} {'against':10s} {'samples':>8s} {'max abs error':>14s} {'max rel error':>14s}  worst signal")
        for c in report.cases:
            print(
                f"{c.name:28s} {c.against:10s} {c.n_samples:8d} {c.max_abs_error:14.3e} {c.max_rel_error:14.3e}  "
                f"{c.worst_signal}{'' if c.passed else '  FAILED'}"
            )
        print(f"{'PASSED' if report.passed else 'FAILED'}: max relative error {report.max_rel_error:.3e} (tolerance {RTOL:g})")
    return 0 if report.passed else 1
