"""The multi-model MIMO design on the reference fighter's ROM (the quick demo's, built from the FOM by ``asefcs run``):
one 10-state compensator from differential aileron and flap to ``nose.ay`` and the antisymmetric wing-tip pair,
designed at 0, 10,000 and 20,000 ft (Mach 0.7), meets every requirement there and at 5,000 and 15,000 ft."""

from __future__ import annotations

import pytest
from conftest import REPO

from asefcs.cli import main
from asefcs.design.mimocheck import DISK_MARGIN, evaluate
from asefcs.design.mimodesign import MimoRequest, design_mimo, plants_of
from asefcs.rom.file import load_rom

pytestmark = pytest.mark.slow

FT = 0.3048
REQUEST = MimoRequest(
    inputs=("ail_left-ail_right", "flap_left-flap_right"),
    outputs=("nose.ay", "wingtip_left.az-wingtip_right.az"),
    targets=((11, 0.03), (8, 0.01)),
    altitudes=(10000 * FT, 0.0, 20000 * FT),
    sample_time=2.02e-3,
)


@pytest.fixture(scope="module")
def fighter_rom(tmp_path_factory):
    base = tmp_path_factory.mktemp("mimo_fighter")
    demo = (REPO / "asefcs" / "data" / "demo.toml").read_text(encoding="utf-8")
    stages = next(line for line in demo.splitlines() if line.startswith("stages = "))
    config = base / "rom.toml"
    config.write_text(demo.replace(stages, 'stages = ["fom", "rombuild", "rom"]'), encoding="utf-8")
    assert main(["run", str(config), "--quick", "--out", str(base / "out")]) == 0
    (path,) = (base / "out" / "cache" / "rom").glob("*/rom.npz")
    return load_rom(path)


def test_multi_model_design_meets_every_requirement_at_five_altitudes(fighter_rom):
    outcome = design_mimo(fighter_rom, REQUEST)
    assert outcome.compensator.nstates == 10
    checks = plants_of(fighter_rom, MimoRequest(**{**REQUEST.__dict__, "altitudes": tuple(a * FT for a in (0, 5000, 10000, 15000, 20000))}))
    report = evaluate(checks, outcome.compensator, outcome.report.requirements)
    for point in report.points:
        req = point.requirements
        assert req["met"], (point.plant.condition.altitude, req)
        assert req["targets"]["antisym fuselage in-plane bending"]["damping_closed"] >= 0.03
        assert req["targets"]["antisym store lateral"]["damping_closed"] >= 0.01
        assert point.disk.alpha >= DISK_MARGIN and point.stable
        assert all(m.gain_margin_db is None or m.gain_margin_db >= 6.0 for m in point.loop_margins)
    assert report.shortfall() <= 0.0
