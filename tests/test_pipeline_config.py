"""A bad run configuration fails before any stage runs, with one line naming the file and the field.

Each case goes through the CLI (``asefcs run``): exit status 2, one line on stderr that names the
config file and the field, and no stage output under ``OUT/cache`` (nothing ran, not even the ROM).
"""

from __future__ import annotations

import pytest

from asefcs.cli import main
from asefcs.errors import ConfigError
from asefcs.pipeline import STAGES, load_run_config, schema_markdown

CASES = {
    "unknown stage": ('[pipeline]\nstages = ["rom", "fom_flight_test"]\n', "pipeline.stages", "unknown stage 'fom_flight_test'"),
    "unknown section": ("[fem]\nconfig = 'fighter.toml'\n", "fem", "unknown stage or section [fem]"),
    "unknown setting": ("[design]\ngain = 3\n", "design.gain", "unknown setting"),
    "missing ROM file": ('[rom]\nsource = "no_such_rom.npz"\n', "rom.source", "no such file"),
    "missing compensator file": ('[design]\ncompensator = "mine.json"\n', "design.compensator", "no such file"),
    "design output not a ROM signal": (
        '[design]\noutput = "nose.yy"\n',
        "design.output",
        "unknown signal 'nose.yy': did you mean 'nose.ay'?",
    ),
    "design input not a ROM surface": ('[design]\ninput = "ail_left-elevon_right"\n', "design.input", "elevon_right"),
    "design mode beyond the ROM's modes": ("[design]\nmode = 12\n", "design.mode", "from 1 to 9"),
    "simulation too short after engage": ('[simulate]\nt_end = "18s"\n', "simulate.t_end", "at least 21"),
    "bad unit": ('[flight]\naltitude = "3 parsecs"\n', "flight.altitude", "parsecs"),
    "wrong kind": ('[analyze]\ntop = "ten"\n', "analyze.top", "expected an integer"),
    "pressure without density": ('[flight]\np_inf = "60000Pa"\n', "flight.rho_inf", "go together"),
    "not TOML": ("[design\n", None, "not valid TOML"),
}


@pytest.mark.parametrize("text, field, message", CASES.values(), ids=CASES.keys())
def test_bad_config_fails_fast_with_one_line(tmp_path, capsys, text, field, message):
    config = tmp_path / "bad.toml"
    config.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert str(config) in lines[0] and message in lines[0]
    if field is not None:
        assert f": {field}: " in lines[0]
    assert not (out / "cache").exists(), "no stage ran"


def test_bad_design_is_refused_before_the_rom_stage_writes_anything(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[pipeline]\nstages = ["verify"]\n[design]\noutput = "tail.ay"\n')
    from asefcs.pipeline import run_pipeline

    with pytest.raises(ConfigError) as error:
        run_pipeline(load_run_config(config), tmp_path / "out")
    assert error.value.file == str(config) and error.value.field == "design.output"
    assert not (tmp_path / "out").exists()


def test_quick_replaces_simulated_durations_only(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[simulate]\nt_end = "60s"\nic_amplitude = 0.3\n')
    normal, quick = (load_run_config(config, quick=q) for q in (False, True))
    assert normal.section("simulate")["t_end"] == 60.0 and quick.section("simulate")["t_end"] < 30.0
    assert quick.section("simulate")["ic_amplitude"] == normal.section("simulate")["ic_amplitude"] == 0.3
    assert quick.section("verify")["t_end"] < normal.section("verify")["t_end"]


def test_units_are_parsed_to_si_and_paths_resolved_from_the_config_directory(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "k.json").write_text('{"num": [1.0], "den": [1.0, 1.0]}')
    config = tmp_path / "run.toml"
    config.write_text('[flight]\naltitude = "10000ft"\n[design]\nsample_time = "2ms"\nrate_limit = "90deg/s"\ncompensator = "sub/k.json"\n')
    c = load_run_config(config)
    assert c.section("flight")["altitude"] == pytest.approx(3048.0)
    assert c.section("design")["sample_time"] == pytest.approx(2e-3)
    assert c.section("design")["rate_limit"] == pytest.approx(90.0 * 3.141592653589793 / 180.0)
    assert c.section("design")["compensator"] == str((tmp_path / "sub" / "k.json").resolve())
    second_fcs = tuple(n for n in STAGES.names() if n.startswith("mimo_"))  # run only when listed (asefcs.pipeline.mimostages)
    assert c.stages == tuple(n for n in STAGES.names() if not STAGES[n].fom and n not in second_fcs), (
        "the example ROM: no FOM stage by default"
    )


def test_schema_lists_every_setting_of_every_stage():
    text = schema_markdown()
    for section in STAGES.sections():
        assert f"## [{section.name}]" in text
        for setting in section.settings:
            assert f"| `{setting.name}` |" in text
