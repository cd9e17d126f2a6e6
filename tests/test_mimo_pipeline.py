"""A MIMO design through ``asefcs run`` (``[design] kind = "mimo"``, and the second family of FCS stages beside a SISO
design) on the ROM with two close modes of opposed residue (tests/mimocases.py): its run config is checked in one line
per mistake before any stage runs; its design file is simulated with rate and position limits acting on every
surface, verified bit for bit and surveyed (the survey's poles and disk margin are the design's); the report sets the
SISO and MIMO designs side by side."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mimocases import close_modes_rom

from asefcs.cli import main
from asefcs.fcs.designfile import load_design
from asefcs.fcs.feedback import fed_back_signals, mix_label
from asefcs.flighttest.flight import TargetMode, surface_activity
from asefcs.rom.file import save_rom

MIMO = """
kind = "mimo"
inputs = ["ail_left-ail_right"]
outputs = ["nose.ay", "wingtip_left.az-wingtip_right.az"]
targets = ["3:0.03", "2:0.01"]
sample_time = "2ms"
"""


@pytest.fixture(scope="module")
def rom_file(tmp_path_factory) -> Path:
    return save_rom(close_modes_rom(), tmp_path_factory.mktemp("mimo_pipeline") / "close.npz")


def _config(directory: Path, rom_file: Path, text: str) -> Path:
    path = directory / "run.toml"
    path.write_text(f'[rom]\nsource = "{rom_file}"\n{text}')
    return path


@pytest.mark.parametrize(
    ("design", "field"),
    [
        ('kind = "mimo"\noutputs = ["nose.ay"]\ntargets = ["3:0.03"]', "design.inputs"),
        (MIMO.replace("ail_left-ail_right", "ail_left-ail_rigth"), "design.inputs"),
        (MIMO.replace('"nose.ay",', '"nose.yy",'), "design.outputs"),
        (MIMO.replace('"3:0.03"', '"3"'), "design.targets"),
        (MIMO.replace('"3:0.03"', '"9:0.03"'), "design.targets"),
        (MIMO.replace('"2:0.01"', '"3:0.01"'), "design.targets"),
        (MIMO + 'altitudes = ["10000furlong"]', "design.altitudes"),
        (MIMO + 'input = "ail_left-ail_right"', "design.input"),
        (MIMO + "order = 3", "design.order"),
        ('inputs = ["ail_left-ail_right"]', "design.inputs"),
    ],
)
def test_a_bad_mimo_design_config_is_one_line_naming_file_and_field(tmp_path, rom_file, capsys, design, field):
    config = _config(tmp_path, rom_file, f'[pipeline]\nstages = ["design"]\n[design]\n{design}\n')
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert "run.toml" in err and field in err, err
    assert not (tmp_path / "out" / "cache" / "design").exists(), "no stage ran"


def test_the_fed_back_signals_are_the_output_mixes():
    assert mix_label(np.array([1.0, 0.0, -1.0]), ("a.ay", "b.az", "c.az")) == "a.ay-c.az"
    assert mix_label(np.array([-0.5, 2.0]), ("a", "b")) == "-0.5*a+2*b"


def test_surface_activity_finds_when_each_limit_acted():
    dt, rate_limit, position_limit = 0.01, 1.0, 0.05
    t = dt * np.arange(20)
    command = np.minimum(rate_limit * t, position_limit)  # rate-limited ramp to the position limit, then held there
    deflection = 0.5 * command
    numbers = surface_activity(
        t,
        {"deflection": np.zeros_like(t), "hinge": np.zeros_like(t)},
        {"deflection": deflection, "hinge": deflection, "command": command},
        rate_limit,
        position_limit,
    )
    w = numbers["with_fcs"]
    assert w["rate_limit_active_s"] == pytest.approx([0.01, 0.05])
    assert w["saturation_active_s"] == pytest.approx([0.05, 0.19])
    assert w["peak_command_deg"] == pytest.approx(np.degrees(position_limit))
    assert w["peak_rate_deg_s"] == pytest.approx(np.degrees(0.5 * rate_limit))
    assert numbers["without_fcs"]["peak_deflection_deg"] == 0.0


SIDE_BY_SIDE = """
[pipeline]
stages = ["design", "simulate", "verify", "mimo_design", "mimo_survey", "mimo_simulate", "mimo_verify"]
[design]
input = "ail_left-ail_right"
output = "nose.ay"
mode = 3
damping = 0.0075
sample_time = "2ms"
restarts = 0
position_limit = "1deg"
[simulate]
t_end = "23s"
ic_amplitude = 40.0
[verify]
t_end = "3s"
[mimo_design]
{mimo}
iterations = 10
position_limit = "1deg"
[mimo_simulate]
t_end = "23s"
ic_amplitude = 40.0
[mimo_verify]
t_end = "3s"
"""


@pytest.fixture(scope="module")
def side_by_side(tmp_path_factory, rom_file):
    directory = tmp_path_factory.mktemp("side_by_side")
    config = _config(directory, rom_file, SIDE_BY_SIDE.format(mimo=MIMO))
    out = directory / "out"
    code = main(["run", str(config), "--out", str(out)])
    return code, out, json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_mimo_design_file_simulates_with_every_surfaces_limits_active(side_by_side):
    summary = side_by_side[2]
    design, sim = summary["results"]["mimo_design"], summary["results"]["mimo_simulate"]
    assert design["kind"] == "mimo" and design["surfaces"] == ["ail_left", "ail_right"]
    files = next(s for s in summary["stages"] if s["name"] == "mimo_design")["files"]
    fcs = load_design(files["design"], rom=close_modes_rom())
    assert fed_back_signals(fcs)[0] == ("nose.ay", "wingtip_left.az-wingtip_right.az")
    for name, s in sim["per_surface"].items():
        assert s["rate_limit_active_s"] is not None and s["saturation_active_s"] is not None, name
        assert s["rate_limit_active_s"][0] >= sim["engage_time_s"], "no limit acts before the FCS engages"
        assert s["peak_command_deg"] <= s["position_limit_deg"] * (1 + 1e-9)
    assert set(sim["fed_back_signals"]) == {"nose.ay", "wingtip_left.az-wingtip_right.az"}
    for s in sim["fed_back_signals"].values():
        assert s["amplitude_after_engage"] < s["amplitude_before_engage"], "every fed-back signal decays after engage"
    figures = next(s for s in summary["stages"] if s["name"] == "mimo_simulate")["files"]
    assert Path(figures["fig14_15_surfaces"]).stat().st_size > 10_000


@pytest.mark.slow
def test_mimo_design_file_verifies_bit_for_bit_in_the_pipeline(side_by_side):
    verify = side_by_side[2]["results"]["mimo_verify"]
    assert verify["passed"] and verify["max_rel_error"] == 0.0


@pytest.mark.slow
def test_mimo_survey_is_the_design_it_surveys(side_by_side):
    results = side_by_side[2]["results"]
    design, survey = results["mimo_design"], results["mimo_survey"]
    point = design["points"][0]
    closed = {m["structural_mode"]: m["damping_closed"] for m in point["modes"]}
    for pole in survey["closed_loop_poles"]:
        assert pole["damping_closed"] == pytest.approx(closed[pole["structural_mode"]], abs=1e-9), pole
    assert survey["disk_margin"]["alpha"] == pytest.approx(point["disk_margin"]["alpha"], rel=1e-6)
    for m in point["loop_margins"]:
        assert survey["loop_margins"][m["surface"]]["gain_margin_db"] == pytest.approx(m["gain_margin_db"], rel=1e-9)
    # S + T = I at either end of the loop: at a frequency where σ̄(S) peaks above 1, σ̄(T) ≥ σ̄(S) − 1
    for where in ("input", "output"):
        s_db, t_db = survey["sigma_max"][f"S_{where}"]["peak_db"], survey["sigma_max"][f"T_{where}"]["peak_db"]
        assert 10 ** (t_db / 20) >= 10 ** (s_db / 20) - 1.0 - 1e-9
    files = next(s for s in side_by_side[2]["stages"] if s["name"] == "mimo_survey")["files"]
    assert sorted(files) == ["mimo_disk", "mimo_loops", "mimo_poles", "mimo_sigma", "mimo_time"]


@pytest.mark.slow
def test_report_sets_siso_and_mimo_side_by_side(side_by_side):
    _, out, summary = side_by_side
    html = (out / "report.html").read_text()
    assert "SISO and MIMO designs side by side" in html
    assert "ζ SISO" in html and "ζ MIMO" in html and "disk margin α at the plant input" in html
    siso, mimo = summary["key_numbers"], summary["key_numbers"]["mimo"]
    assert siso["input"] == "ail_left-ail_right" and "kind" not in siso, "the SISO headline numbers stay the SISO design's"
    assert mimo["kind"] == "mimo" and set(mimo["targets"]) == {"close_a", "close_b"}
    assert set(mimo["rom_per_surface"]) == {"ail_left", "ail_right"}


@pytest.mark.slow
def test_report_of_a_design_whose_closed_loop_is_unstable_says_so(side_by_side):
    """An unstable closed loop has disk margin 0 and no frequency where it is least (None in the summary): the report
    said nothing and the run ended in a TypeError after every stage had run."""
    from asefcs.report.html import render_html

    summary = json.loads(json.dumps(side_by_side[2]))
    for point in summary["results"]["mimo_design"]["points"]:
        point["disk_margin"].update(alpha=0.0, frequency_hz=None)
        point["closed_loop_stable"] = False
    assert "0.000 (the closed loop is unstable)" in render_html(summary)


def test_target_mode_of_a_mimo_design_is_the_nearest_design_points():
    design = {
        "points": [
            {
                "altitude_m": 0.0,
                "modes": [{"structural_mode": "m", "freq_hz_open": 1.0, "damping_open": 0.1, "freq_hz_closed": 1.1, "damping_closed": 0.2}],
            },
            {
                "altitude_m": 3000.0,
                "modes": [{"structural_mode": "m", "freq_hz_open": 2.0, "damping_open": 0.3, "freq_hz_closed": 2.1, "damping_closed": 0.4}],
            },
        ]
    }
    target = TargetMode.of_mimo_design(design, "m", 3048.0)
    assert (target.freq_hz_open, target.damping_closed) == (2.0, 0.4)
