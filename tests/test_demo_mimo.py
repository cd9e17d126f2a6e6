"""`asefcs demo --mimo --quick` as a user runs it: the demo's SISO chain and a MIMO design beside it, the report setting
them side by side. Checked against what the chain must do whatever the MIMO design reaches: the SISO numbers are the
demo's own kind, the MIMO design file is flown through every stage, its compiled FCS agrees bit for bit, every surface
and every fed-back signal is reported in the ROM and in the FOM, and every target mode's damping is identified in the
FOM from a flight started in its own shape."""

import json
import shutil
import subprocess

import pytest


def check_demo_mimo(summary: dict, html: str) -> None:
    k, m = summary["key_numbers"], summary["key_numbers"]["mimo"]
    results = summary["results"]
    assert [s["name"] for s in summary["stages"]][-5:] == ["mimo_design", "mimo_survey", "mimo_simulate", "mimo_verify", "mimo_flight_test"]
    assert "kind" not in k and k["input"] == "ail_left-ail_right", "the SISO headline numbers are the SISO design's"
    assert k["fom_amplitude_ratio"] >= 3.0 and k["verify_max_rel_error"] == 0.0
    design = results["mimo_design"]
    assert m["kind"] == "mimo" and set(m["targets"]) == {t["structural_mode"] for t in design["target_modes"]}
    assert results["mimo_verify"]["passed"] and results["mimo_verify"]["max_rel_error"] == 0.0
    surfaces = set(design["surfaces"])
    assert set(m["rom_per_surface"]) == surfaces and set(m["fom_per_surface"]) == surfaces
    for name, s in m["fom_per_surface"].items():
        limit = results["mimo_flight_test"]["per_surface"][name]["rate_limit_deg_s"]
        assert s["peak_rate_deg_s"] <= limit * (1 + 1e-9), "the actuator output never outruns the rate limit"
    assert set(m["fom_reduction"]) == set(design["outputs"])
    assert set(m["fom_target_damping"]) == set(m["targets"])
    first = design["target_modes"][0]["structural_mode"]
    assert m["fom_target_damping"][first]["fom_closed_vs_rom_closed"] <= 0.2, "the first target's damping, FOM as ROM"
    assert "SISO and MIMO designs side by side" in html and "ζ SISO" in html


@pytest.mark.slow
def test_asefcs_demo_mimo_quick(tmp_path):
    exe = shutil.which("asefcs")
    assert exe, "the asefcs console script is installed by `pip install`"
    out = tmp_path / "demo_mimo"
    done = subprocess.run([exe, "demo", "--mimo", "--quick", "--out", str(out)], capture_output=True, text=True, timeout=1800)
    assert done.returncode in (0, 1), done.stderr
    assert ("every stage passed" in done.stdout) == (done.returncode == 0)
    check_demo_mimo(json.loads((out / "summary.json").read_text()), (out / "report.html").read_text())
