"""Flutter of the AGARD 445.6 weakened wing in air with the ROM built from the TSD FOM
(examples/agard445_tsd.toml) against Yates's measurements (NASA TM-100492, 1987); with ``--fom uvlm``
the ROM built from the UVLM FOM of the same structure (examples/agard445_aero.toml, balanced POD),
the subsonic cross-check of the two aerodynamic models.

At each Mach number the ROM is built about the measured flutter point (speed, density), then swept
in speed at that density; the flutter speed index is V_f / (b_s ω_α √μ) with Yates's normalisation:
root semichord b_s = 0.9165 ft, ω_α = 239.3 rad/s and the measured mass ratio μ. ``docs/tsd.md``
records the numbers.

    python3 examples/agard445_tsd_flutter.py [--mach 0.499 0.678 0.954] [--fom tsd|uvlm] [--out build/agard445_tsd]
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import time
from pathlib import Path

import numpy as np

from asefcs.analysis.flutter import speed_sweep
from asefcs.rombuild.build import build_rom

#: The FOM of each aerodynamic model: the TSD, or the UVLM (Prandtl-Glauert) on the same structure and planform.
EXAMPLES = {"tsd": Path(__file__).with_name("agard445_tsd.toml"), "uvlm": Path(__file__).with_name("agard445_aero.toml")}
FT = 0.3048
SLUG_FT3 = 515.379
B_S, OMEGA_ALPHA = 0.9165 * FT, 239.3
#: Yates 1987, the tests in air: Mach -> (density slug/ft^3, mass ratio, flutter speed ft/s, speed index, frequency rad/s).
MEASURED = {
    0.499: (0.000830, 33.465, 565.8, 0.4459, 128.1),
    0.678: (0.000404, 68.753, 759.1, 0.4174, 113.0),
    0.901: (0.000193, 143.92, 973.4, 0.3700, 101.1),
    0.954: (0.000123, 225.82, 1008.4, 0.3059, 91.1),
}


def cpu_seconds() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def flutter_point(mach: float, *, fom: str, fluid_states: int, impulse_steps: int) -> dict:
    """The flutter speed, frequency and index at ``mach`` of the ROM built from the ``fom`` FOM, against the measurement."""
    rho_slug, mu, v_ft, index, freq = MEASURED[mach]
    rho, v_exp = rho_slug * SLUG_FT3, v_ft * FT
    wall, cpu = time.perf_counter(), cpu_seconds()
    built = build_rom(EXAMPLES[fom], modes=4, fluid_states=fluid_states, impulse_steps=impulse_steps, speed=v_exp, rho=rho, mach=mach)
    # The impulse tail: the TSD ROM's records (the UVLM ROM is a balanced POD, without one).
    build = {
        "wall_s": time.perf_counter() - wall,
        "cpu_s": cpu_seconds() - cpu,
        "tail": getattr(built.linear, "tail", None),
        "fluid_states": built.rom.n_w,
    }
    print(f"Mach {mach}: ROM built, {json.dumps(build)}", flush=True)
    sweep = speed_sweep(built.rom, np.linspace(0.4 * v_exp, 1.8 * v_exp, 141), rho)
    f = sweep.flutter
    out = {
        "mach": mach,
        "fom": fom,
        "rho_kg_m3": rho,
        "measured": {"speed_m_s": v_exp, "index": index, "freq_rad_s": freq},
        "rom_build": build,
    }
    if f is None:
        out["flutter"] = None
        return out
    vfi = f.value / (B_S * OMEGA_ALPHA * math.sqrt(mu))
    out["flutter"] = {
        "speed_m_s": f.value,
        "index": vfi,
        "index_error": vfi / index - 1.0,
        "freq_rad_s": 2.0 * math.pi * f.freq_hz,
        "mode": sweep.mode_names[f.mode],
    }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mach", type=float, nargs="+", default=[0.499, 0.678, 0.954], choices=sorted(MEASURED))
    parser.add_argument("--fom", choices=sorted(EXAMPLES), default="tsd", help="the FOM the ROM is built from (default tsd)")
    parser.add_argument("--fluid-states", type=int, default=42)
    parser.add_argument("--impulse-steps", type=int, default=60)
    parser.add_argument("--out", type=Path, default=Path("build/agard445_tsd"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    points = []
    for mach in args.mach:
        points.append(flutter_point(mach, fom=args.fom, fluid_states=args.fluid_states, impulse_steps=args.impulse_steps))
        print(json.dumps(points[-1]), flush=True)
    (args.out / f"flutter_{args.fom}_{'_'.join(map(str, args.mach))}.json").write_text(json.dumps(points, indent=1))


if __name__ == "__main__":
    main()
