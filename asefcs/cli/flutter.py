"""``asefcs flutter``: the flutter boundary of a ROM by a tracked eigenvalue sweep (N of Eq. 8).

Sweep altitude at the ROM's Mach number (``--altitudes 0:40000ft:200``) or true airspeed at fixed
density (``--speeds 50:300:200 --rho 1.225``, m/s by default). A unit on STOP applies to a bare START.
Prints the boundary (altitude or speed, dynamic pressure, frequency) and, with ``--out``, writes
flutter.png (damping and frequency of the tracked modes against the swept variable).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigError
from ..units import parse_quantity, parse_range
from .common import add_rom_argument, load_rom_argument, output_dir, print_json

if TYPE_CHECKING:
    from ..analysis.flutter import FlutterResult

_MAX_POINTS = 100_000


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "flutter",
        help="flutter boundary by an altitude or speed sweep with mode tracking",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_rom_argument(parser)
    parser.add_argument("--altitudes", metavar="A:B:N", help="altitude sweep at the ROM's Mach number, e.g. 0:40000ft:200")
    parser.add_argument("--speeds", metavar="A:B:N", help="true airspeed sweep at fixed density, e.g. 50:300:200 (m/s)")
    parser.add_argument("--rho", metavar="R", help="density of a speed sweep, e.g. 1.225 or 1.225kg/m3")
    parser.add_argument("--out", metavar="DIR", help="write flutter.png to DIR")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    parser.set_defaults(run=run)


def sweep_values(text: str, dimension: str, field: str) -> np.ndarray:
    """The N points of ``A:B:N`` (see :func:`asefcs.units.parse_range`)."""
    start, stop, count = parse_range(text, dimension, field=field)
    if count > _MAX_POINTS:
        raise ConfigError(f"expected at most {_MAX_POINTS} points, got {count}", field=field)
    return np.linspace(start, stop, count)


def run(args: argparse.Namespace) -> int:
    from ..analysis.figures import plot_flutter
    from ..analysis.flutter import altitude_sweep, speed_sweep

    if (args.altitudes is None) == (args.speeds is None):
        raise ConfigError("give exactly one of --altitudes A:B:N or --speeds A:B:N (with --rho)", field="--altitudes")
    if args.altitudes is not None and args.rho is not None:
        raise ConfigError("--rho goes with --speeds, not with --altitudes", field="--rho")
    if args.speeds is not None:
        if args.rho is None:
            raise ConfigError("a speed sweep needs the density, e.g. --rho 1.225", field="--rho")
        speeds = sweep_values(args.speeds, "speed", "--speeds")
        density = parse_quantity(args.rho, "density", field="--rho")
    else:
        altitudes = sweep_values(args.altitudes, "length", "--altitudes")
    rom = load_rom_argument(args.rom)
    out = output_dir(args.out)
    result = altitude_sweep(rom, altitudes) if args.speeds is None else speed_sweep(rom, speeds, density)
    figure = None
    if out is not None:
        figure = out / "flutter.png"
        plot_flutter(result, figure)
    if args.json:
        payload = result.to_dict()
        payload["figure"] = figure
        print_json(payload)
    else:
        _print_summary(result, figure)
    return 0


def _print_summary(result: FlutterResult, figure) -> None:
    from ..analysis.flutter import ALTITUDE

    name, unit = ("altitude", "m") if result.variable == ALTITUDE else ("speed", "m/s")
    print(
        f"flutter sweep: {result.values.size} {name}s from {result.values[0]:.6g} to {result.values[-1]:.6g} {unit}, "
        f"Mach {result.mach:g}" + ("" if result.density is None else f", density {result.density:g} kg/m^3")
    )
    print(f"{'mode':>4}  {'name':<40} {'f_first Hz':>10} {'zeta_first':>10} {'f_last Hz':>10} {'zeta_last':>10}")
    for k, mode in enumerate(result.mode_names):
        print(
            f"{k + 1:>4}  {mode:<40} {result.freq_hz[0, k]:>10.3f} {result.damping[0, k]:>10.4f} "
            f"{result.freq_hz[-1, k]:>10.3f} {result.damping[-1, k]:>10.4f}"
        )
    f = result.flutter
    if f is not None:
        print(
            f"flutter {name}: {f.value:.6g} {unit}, dynamic pressure {f.dynamic_pressure:.6g} Pa, "
            f"frequency {f.freq_hz:.4g} Hz, mode {f.mode + 1} ({result.mode_names[f.mode]})"
        )
    elif result.unstable_at_start:
        print("no flutter boundary in the range: a mode is already unstable at the lowest dynamic pressure")
    else:
        print("no flutter in the range")
    if figure is not None:
        print(f"figure: {figure}")
