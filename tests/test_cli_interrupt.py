"""SIGINT to a real ``asefcs`` process prints one line and exits with 130: while its modules load, during a FOM
time loop (and the run resumes from its last checkpoint), and while the kernel is busy in one long call with the
GIL released (a static equilibrium of a 4,000-panel lattice), where it takes effect when the call returns."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time

import pytest
from fomcases import small_goland

from asefcs.fom import read_run


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far (/proc/PID/stat, fields 14 and 15)."""
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _default_sigint() -> None:
    """In the child: SIGINT's default action, whatever the test runner inherited (a job started in the background by
    a non-interactive shell ignores SIGINT, and so, rightly, does a Python started from it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "asefcs", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint
    )


def _interrupt_when(process: subprocess.Popen, cpu_s: float, timeout: float = 300.0) -> None:
    """Send SIGINT once ``process`` has used ``cpu_s`` of CPU time (it must still be running then)."""
    deadline = time.monotonic() + timeout
    while _cpu_seconds(process.pid) < cpu_s:
        assert process.poll() is None, "the process ended before it was interrupted"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)


def _one_line_130(process: subprocess.Popen, *commands: str) -> str:
    out, err = process.communicate(timeout=600)
    assert process.returncode == 130, (process.returncode, err[-2000:])
    assert err in [f"{command}: interrupted\n" for command in commands], err[-2000:]
    return out


def _baseline_cpu(config) -> float:
    """CPU time of a whole ``asefcs static`` of the small Goland wing: start-up, model, a trivial static solve."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "asefcs", "static", str(config)], capture_output=True, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


@pytest.mark.parametrize("cpu_s", [0.1, 0.25, 0.5, 1.0])
def test_sigint_while_loading_is_one_line_and_130(tmp_path, cpu_s):
    """An interrupt in an extension module's import (numpy, h5py, matplotlib) ended in a traceback, an ImportError, or
    the process killed by the signal (status -2) after the handler had printed its line."""
    process = _start("static", str(small_goland(tmp_path)))
    _interrupt_when(process, cpu_s)
    # Before the arguments are parsed the line names the program alone.
    assert _one_line_130(process, "asefcs", "asefcs static") == ""


def test_sigint_in_the_time_loop_is_130_and_the_run_resumes(tmp_path):
    config = small_goland(tmp_path)
    baseline = _baseline_cpu(config)
    out = tmp_path / "run.h5"
    args = ("fom", str(config), "--ic-mode", "1", "--out", str(out), "--checkpoint-every", "20", "--no-progress")
    process = _start(*args, "--t-end", "30s")
    _interrupt_when(process, baseline + 2.0)
    assert _one_line_130(process, "asefcs fom") == ""
    run = read_run(out)
    rows, dt = len(run["t"]), float(run["attrs"]["dt"])
    assert rows > 20 and (rows - 1) % 20 == 0, "the run file holds the rows up to the last checkpoint"
    resumed = subprocess.run(
        [sys.executable, "-m", "asefcs", *args, "--t-end", f"{(rows + 9) * dt}s", "--resume"], capture_output=True, text=True
    )
    assert resumed.returncode == 0, resumed.stderr
    assert len(read_run(out)["t"]) == rows + 10


def test_sigint_while_the_kernel_is_busy_is_130_when_the_call_returns(tmp_path):
    small = small_goland(tmp_path)
    big = tmp_path / "big.toml"
    big.write_text(small.read_text().replace("n_chord = 4", "n_chord = 20").replace("n_span = 4", "n_span = 100"))
    baseline = _baseline_cpu(small)
    process = _start("static", str(big))
    # The static equilibrium of the 4,000-panel lattice is one kernel call of about 3.4 s CPU beyond the small one (faer LU).
    _interrupt_when(process, baseline + 1.0)
    assert _one_line_130(process, "asefcs static") == "", "the interrupt stopped the run before it printed its result"


def test_an_interrupt_dropped_in_a_finalizer_is_delivered_again():
    """SIGINT that lands in a weakref callback or ``__del__`` raises there, and Python drops the exception after
    printing it (seen once in CI: the FOM run went on to exit 0). The CLI's unraisable hook silences it and sends
    SIGINT again, which lands in the program."""
    from types import SimpleNamespace

    from asefcs.cli import _Interrupts

    # SIGINT's default action, whatever the test runner inherited (an inherited SIG_IGN is kept by the CLI).
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with _Interrupts() as interrupts:
            sys.unraisablehook(SimpleNamespace(exc_value=KeyboardInterrupt(), exc_type=KeyboardInterrupt))
            with pytest.raises(KeyboardInterrupt):
                deadline = time.monotonic() + 5.0
                while time.monotonic() < deadline:
                    time.sleep(0.01)
            assert interrupts.seen
    finally:
        signal.signal(signal.SIGINT, inherited)
