"""``asefcs run CONFIG`` and ``asefcs demo``: the whole chain in one command, with one report.

``run`` reads a TOML run configuration (``asefcs run --schema`` prints its schema), checks every
stage's settings before the first stage starts, runs the stages (or reuses their cached outputs
under ``OUT/cache``; ``--force`` recomputes them) and writes ``OUT/report.html`` (self-contained,
figures embedded) and ``OUT/summary.json``. ``demo`` is ``run`` on the built-in configuration
``examples/demo.toml``: the reference fighter's FOM at Mach 0.7 and 10,000 ft, the ROM built from it,
differential aileron to nose lateral acceleration, and the flight test of the compiled FCS in the FOM.
``demo --mimo`` runs ``data/demo_mimo.toml``: the same, and beside it a MIMO design (docs/mimo.md) flown through
the same chain by the second family of FCS stages, the two side by side in the report.
``--quick`` takes each setting's quick value: a coarser FOM and shorter runs.

Exit status: 0 when every stage passed, 1 when a stage did not (the design missed a requirement,
the compiled FCS disagreed; the report is still written), 2 for a user error.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import ConfigError
from ..fileio import package_path
from .common import output_dir, print_json

#: The built-in configuration of ``asefcs demo``, beside the package like the code-generation templates.
DEMO_CONFIG = package_path("data", "demo.toml")
#: The built-in configuration of ``asefcs demo --mimo``: the demo's SISO design and a MIMO design side by side.
DEMO_MIMO_CONFIG = package_path("data", "demo_mimo.toml")


def register(subparsers) -> None:
    run_parser = subparsers.add_parser(
        "run",
        help="run the whole chain from one TOML config and write the report",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run_parser.add_argument("config", nargs="?", metavar="CONFIG", help="run configuration (TOML)")
    run_parser.add_argument("--schema", action="store_true", help="print the schema of the run configuration and exit")
    _common(run_parser, default_out="out/<config name>")
    run_parser.set_defaults(run=run)
    demo_parser = subparsers.add_parser(
        "demo",
        help="the whole chain on the built-in example (examples/demo.toml)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _common(demo_parser, default_out="out/demo (out/demo_mimo with --mimo)")
    demo_parser.add_argument(
        "--mimo", action="store_true", help="also fly a MIMO design (docs/mimo.md) beside the SISO one: data/demo_mimo.toml"
    )
    demo_parser.set_defaults(run=demo, config=None, schema=False)


def _common(parser: argparse.ArgumentParser, default_out: str) -> None:
    parser.add_argument("--out", metavar="DIR", help=f"output directory (default {default_out})")
    parser.add_argument("--force", action="store_true", help="recompute every stage instead of reusing cached outputs")
    parser.add_argument("--quick", action="store_true", help="each setting's quick value: a coarser FOM and shorter runs (a smoke test)")
    parser.add_argument("--json", action="store_true", help="print the JSON summary on stdout")


def run(args: argparse.Namespace) -> int:
    if args.schema:
        from ..pipeline import schema_markdown

        print(schema_markdown())
        return 0
    if args.config is None:
        raise ConfigError("give a run configuration (TOML), or --schema", field="CONFIG")
    out = args.out if args.out is not None else str(Path("out") / Path(args.config).stem)
    return _run(args.config, out, args)


def demo(args: argparse.Namespace) -> int:
    config = DEMO_MIMO_CONFIG if args.mimo else DEMO_CONFIG
    if not config.is_file():
        raise ConfigError("the built-in demo configuration is missing (it ships as package data)", file=str(config))
    return _run(config, args.out if args.out is not None else str(Path("out") / config.stem), args)


def _run(config_path, out: str, args: argparse.Namespace) -> int:
    from ..pipeline import load_run_config, run_pipeline

    config = load_run_config(config_path, quick=args.quick)
    directory = output_dir(out)
    result = run_pipeline(config, directory, force=args.force)
    if args.json:
        print_json(result.summary)
    else:
        for line in _headline(result.summary):
            print(line)
    print(f"wrote {result.report_path} and {result.summary_path}", file=sys.stderr if args.json else sys.stdout)
    return 0 if result.passed else 1


def _headline(summary: dict) -> list[str]:
    k = summary["key_numbers"]
    lines = _numbers_lines(k)
    if "mimo" in k:
        lines += [f"second FCS: {line}" for line in _numbers_lines(k["mimo"])]
    lines.append("every stage passed" if summary["passed"] else "a stage did NOT pass: see the report")
    return lines


def _numbers_lines(k: dict) -> list[str]:
    lines = []
    if k.get("kind") == "mimo":
        targets = ", ".join(
            f"mode {t['mode']} {t['damping_open']:.4f} -> {t['damping_closed']:.4f} (target {t['damping_target']:g})"
            for t in k["targets"].values()
        )
        gm, pm = k["gain_margin_db"], k["phase_margin_deg"]
        lines.append(
            f"MIMO design {' + '.join(k['inputs'])} -> {' + '.join(k['outputs'])}, {k['order']} states: {targets}; "
            f"gain margin {'unbounded' if gm is None else f'{gm:.1f} dB'}, phase margin {'unbounded' if pm is None else f'{pm:.1f} deg'}, "
            f"disk margin {k['disk_margin_alpha']:.3f}; requirements {'met' if k['design_met'] else 'NOT met'}"
        )
    elif "target_mode" in k:
        gm, pm = k["gain_margin_db"], k["phase_margin_deg"]
        lines.append(
            f"design {k['input']} -> {k['output']}, mode {k['target_mode']} ({k['target_mode_frequency_hz']:.3f} Hz): "
            f"damping {k['target_mode_damping_open']:.4f} -> {k['target_mode_damping_closed']:.4f} (target {k['damping_target']}), "
            f"gain margin {'unbounded' if gm is None else f'{gm:.1f} dB'}, phase margin {'unbounded' if pm is None else f'{pm:.1f} deg'}"
        )
    if k.get("flutter_altitude_m") is not None:
        lines.append(f"flutter at {k['flutter_altitude_m']:.0f} m, {k['flutter_freq_hz']:.3f} Hz")
    if "peak_deflection_deg" in k:
        span = k["rate_limit_active_s"]
        lines.append(
            f"ROM flight: peak deflection {k['peak_deflection_deg']:.2f} deg, rate limit "
            + ("never active" if span is None else f"active {span[0]:.3f} s to {span[1]:.3f} s")
            + f", {k['oscillation_signal']} oscillation {k['oscillation_reduction']:.1f}x smaller 5 s after engage"
        )
    if "fom_amplitude_ratio" in k:
        lines.append(
            f"FOM flight test: nose.ay amplitude {k['fom_amplitude_ratio']:.1f}x smaller with the compiled FCS 5 s in; "
            f"target-mode damping {k['fom_damping_open']:.4f} -> {k['fom_damping_closed']:.4f} (ROM {k['rom_damping_closed_identified']:.4f}); "
            f"ROM-FOM correlation {k['rom_fom_correlation_open']:.3f} open, {k['rom_fom_correlation_closed']:.3f} closed"
        )
    if "verify_passed" in k:
        lines.append(f"compiled FCS {'PASSED' if k['verify_passed'] else 'FAILED'} (max relative error {k['verify_max_rel_error']:.1e})")
    return lines
