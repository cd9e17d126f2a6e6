"""A resumed FOM run continues the run it claims to, or is refused: a stale checkpoint, another FCS design, an
edited structural file, a run file of another run; and the run's bad arguments are one line, exit 2."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from fomcases import EXAMPLES, small_fighter, small_goland

from asefcs.cli import main
from asefcs.errors import ConfigError
from asefcs.flighttest.link import design_fcs
from asefcs.fom import FullOrderModel, flow_condition, load_config, read_run, run_fom
from asefcs.fom.checkpoint import checkpoint_path


def goland_model(path):
    config = load_config(path)
    return FullOrderModel(config, flow_condition(config))


def test_a_new_run_removes_the_old_checkpoint_and_a_stale_one_is_refused(tmp_path):
    """The silent corruption: a new run (no --resume) truncated the HDF5 but left RUN.h5.ckpt.npz, and a later
    --resume continued from it with the rows before the checkpoint all zeros."""
    model = goland_model(small_goland(tmp_path))
    out = tmp_path / "run.h5"
    run_fom(model, t_end=12 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=4)
    ckpt = checkpoint_path(out)
    stale = tmp_path / "stale.ckpt.npz"
    shutil.copy(ckpt, stale)
    run_fom(model, t_end=3 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out)
    assert not ckpt.exists()
    with pytest.raises(ConfigError, match="no checkpoint"):
        run_fom(model, t_end=16 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, resume=True)
    shutil.copy(stale, ckpt)
    with pytest.raises(ConfigError, match="written by another run than the checkpoint"):
        run_fom(model, t_end=16 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, resume=True)
    assert len(read_run(out)["t"]) == 4


def test_a_run_file_shorter_than_its_checkpoint_is_refused(tmp_path):
    import h5py

    model = goland_model(small_goland(tmp_path))
    out = tmp_path / "run.h5"
    run_fom(model, t_end=8 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=8)
    with h5py.File(out, "a") as f:
        f["t"].resize(3, axis=0)
    with pytest.raises(ConfigError, match="fewer than the checkpoint's 9 rows of 't'"):
        run_fom(model, t_end=12 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=8, resume=True)


def test_resume_with_an_edited_structural_file_is_refused(tmp_path):
    structure = tmp_path / "goland.toml"
    shutil.copy(EXAMPLES / "goland.toml", structure)
    fom = small_goland(tmp_path)
    fom.write_text(fom.read_text().replace((EXAMPLES / "goland.toml").as_posix(), structure.as_posix()))
    model = goland_model(fom)
    out = tmp_path / "run.h5"
    run_fom(model, t_end=4 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=2)
    structure.write_text(structure.read_text().replace("GJ = 0.99e6", "GJ = 0.98e6"))
    with pytest.raises(ConfigError, match="belongs to another model"):
        run_fom(goland_model(fom), t_end=8 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=2, resume=True)


def _design(tmp_path, name: str, dt: float, **changes) -> str:
    data = json.loads((EXAMPLES / "oscillation_reduction.json").read_text())
    data.update(sample_time=dt, **changes)
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return str(path)


@pytest.fixture(scope="module")
def fighter(tmp_path_factory):
    path = small_fighter(tmp_path_factory.mktemp("fighter"))
    config = load_config(path)
    return path, FullOrderModel(config, flow_condition(config))


def test_resume_with_another_fcs_design_of_the_same_signals_is_refused(fighter, tmp_path):
    _, model = fighter
    first = _design(tmp_path, "a.json", model.dt, engage_time=0.0)
    data = json.loads((tmp_path / "a.json").read_text())
    data["blocks"]["comp"]["D"] = [[2.0 * d for d in row] for row in data["blocks"]["comp"]["D"]]
    data["blocks"]["comp"]["C"] = [[2.0 * c for c in row] for row in data["blocks"]["comp"]["C"]]
    (tmp_path / "b.json").write_text(json.dumps(data))
    out = tmp_path / "run.h5"
    run_fom(model, t_end=4 * model.dt, fcs=design_fcs(first), ic_mode=1, ic_amplitude=0.02, out=out, checkpoint_every=2)
    with pytest.raises(ConfigError, match="another model, flow or FCS"):
        run_fom(model, t_end=8 * model.dt, fcs=design_fcs(tmp_path / "b.json"), ic_mode=1, ic_amplitude=0.02, out=out, resume=True)


def one_line_exit_2(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_bad_fom_arguments_are_one_line(fighter, tmp_path, capsys):
    path, model = fighter
    base = ["fom", str(path), "--t-end", "0.01s", "--no-progress"]
    assert "found a directory" in one_line_exit_2(capsys, base + ["--out", str(tmp_path)])
    assert "--checkpoint-every" in one_line_exit_2(capsys, base + ["--out", str(tmp_path / "r.h5"), "--checkpoint-every", "-2"])
    err = one_line_exit_2(capsys, base + ["--fcs", str(EXAMPLES / "goland.toml")])
    assert "goland.toml" in err
    err = one_line_exit_2(capsys, base + ["--fcs", str(EXAMPLES / "oscillation_reduction.json")])
    assert "sample_time: the FCS samples every 1 ms, the FOM steps every 2.02 ms" in err
    h5 = tmp_path / "r.h5"
    assert main(base + ["--out", str(h5), "--checkpoint-every", "2"]) == 0
    capsys.readouterr()
    ckpt = checkpoint_path(h5)
    ckpt.write_bytes(ckpt.read_bytes()[:200])
    assert "corrupt" in one_line_exit_2(capsys, base + ["--out", str(h5), "--resume"])
    ckpt.write_bytes(b"not a checkpoint")
    assert "corrupt" in one_line_exit_2(capsys, base + ["--out", str(h5), "--resume"])
    assert h5.is_file() and len(read_run(h5)["t"]) == 6


def test_the_fcs_engage_time_past_t_end_is_said_and_the_fcs_can_engage_at_the_start(fighter, tmp_path, capsys):
    path, model = fighter
    late = _design(tmp_path, "late.json", model.dt, engage_time=15.0)
    base = ["fom", str(path), "--t-end", f"{6 * model.dt}s", "--no-progress", "--ic-mode", "1", "--ic-amplitude", "0.02m", "--fcs", late]
    assert main(base + ["--out", str(tmp_path / "late.h5")]) == 0
    err = capsys.readouterr().err
    assert "the FCS never engaged: its engage time 15 s is past --t-end" in err and err.count("\n") == 1
    assert not np.any(read_run(tmp_path / "late.h5")["hinge_moment"])
    assert main(base + ["--out", str(tmp_path / "start.h5"), "--engage-at-start", "--json"]) == 0
    captured = capsys.readouterr()
    assert "never engaged" not in captured.err and json.loads(captured.out)["fcs_engaged"] is True
    assert np.any(read_run(tmp_path / "start.h5")["hinge_moment"][1:])


def test_a_checkpoint_whose_steps_do_not_replay_on_this_model_is_refused(tmp_path):
    """Replay records of another layout (a checkpoint of another version: the modal d and v of each step where this
    one replays the hinge moments) end in one line naming the checkpoint, not a kernel traceback."""
    model = goland_model(small_goland(tmp_path))
    out = tmp_path / "run.h5"
    run_fom(model, t_end=4 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=4)
    ckpt = checkpoint_path(out)
    fields = dict(np.load(ckpt))
    fields["history"] = np.zeros((4, 2 * model.n_modes))
    with open(ckpt, "wb") as handle:
        np.savez(handle, **fields)
    with pytest.raises(ConfigError, match=r"cannot be replayed on this model.*hinge moments") as error:
        run_fom(model, t_end=8 * model.dt, ic_mode=1, ic_amplitude=0.05, out=out, checkpoint_every=4, resume=True)
    assert error.value.field == "--resume" and "\n" not in str(error.value)
