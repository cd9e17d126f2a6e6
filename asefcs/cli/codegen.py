"""``asefcs codegen``: the design file's discrete FCS as a self-contained Rust crate (section V.A).

Writes Cargo.toml, src/lib.rs (``#![no_std]``, create/destroy behind the default ``std`` feature),
include/<prefix>.h (the C ABI), tests/recorded.rs, vectors/test_vectors.csv (bit-exact test vectors of the
Python reference) and the FMU's sources (fmu/) under -o DIR. With --build, also compiles the crate to a
shared library in the cache (by design hash) and prints its path; with --static, to a no_std static
library. With --fmu, -o names the FMI 2.0 Co-Simulation FMU to write (docs/fmu.md). --prefix replaces the
``asefcs_fcs_`` of every C name, so that two designs link into one program.
"""

from __future__ import annotations

import argparse

from .common import print_json


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "codegen",
        help="generate the Rust source (C ABI), a static library or an FMU of a design's discrete FCS",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("design", metavar="DESIGN", help="design file (JSON)")
    parser.add_argument("-o", "--out", metavar="PATH", required=True, help="directory of the generated crate (with --fmu: the .fmu file)")
    parser.add_argument("--build", action="store_true", help="also compile it to a shared library (cached by design hash)")
    parser.add_argument("--static", action="store_true", help="also compile it to a no_std static library (cached by design hash)")
    parser.add_argument("--fmu", action="store_true", help="write an FMI 2.0 Co-Simulation FMU to -o instead of the crate")
    parser.add_argument("--prefix", metavar="NAME_", help="prefix of every C name instead of asefcs_fcs_ (e.g. pitch_fcs_)")
    parser.add_argument("--cache-dir", metavar="DIR", help="library cache (default $ASEFCS_CACHE_DIR or ~/.cache/asefcs/fcs)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..codegen import provenance
    from ..codegen.generate import generate
    from ..fcs.designfile import load_design

    design = load_design(args.design)
    fcs = design.discretise()
    origin = provenance.collect(fcs, design, args.design)
    options = {"cache_dir": args.cache_dir, "source": args.design, "origin": origin, "prefix": args.prefix}
    if args.fmu:
        from ..codegen.build import build_fmu

        built = build_fmu(fcs, args.out, **options)
        payload = {"design_hash": fcs.design_hash, "fmu": str(built.path), "build_seconds": built.seconds}
        print_json(payload) if args.json else print(
            f"FMU {built.path} (design hash {fcs.design_hash[:16]}, built in {built.seconds:.2f} s)"
        )
        return 0
    crate = generate(fcs, source=args.design, origin=origin, prefix=args.prefix)
    out = crate.write(args.out)
    payload = {"design_hash": crate.design_hash, "crate": str(out), "package": crate.package_name, "files": sorted(crate.files)}
    lines = [f"generated {crate.package_name} (design hash {crate.design_hash[:16]}) in {out}"]
    from ..codegen.build import build, build_static

    for wanted, key, builder in ((args.build, "library", build), (args.static, "static_library", build_static)):
        if wanted:
            built = builder(fcs, **options)
            payload.update({key: str(built.library), f"{key}_cached": built.cached, f"{key}_seconds": built.seconds})
            lines.append(f"{key.replace('_', ' ')} {built.library} ({'cached' if built.cached else f'built in {built.seconds:.2f} s'})")
    if args.json:
        print_json(payload)
    else:
        print("\n".join(lines))
    return 0
