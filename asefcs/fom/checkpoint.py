"""Checkpoints of a full-order-model run: written atomically every N steps, read by ``--resume``.

A checkpoint holds the structural state (coordinates q, rates, generalised-α acceleration variable:
modal, or the reduced DOFs of the nonlinear structure; the generalised aerodynamic forces at the
last two steps), the hinge moments held and pending, the FCS state vector (``FcsRuntime.state``),
the sample counters, and the replay record of every step so far (the kernel state's ``replay``:
with the UVLM the hinge moments held over the step). The UVLM's wake and circulation history are
rebuilt on resume by redoing those steps as the run did them, sub-iterations and all (the later
sub-iterations of a step reuse the first's influence matrix and old-wake velocity, so that a step
costs little more than one UVLM solve, and only a step redone the same way repeats it bitwise):
the kernels offer no state export, and the replay reproduces their state bitwise (the nonlinear
kernel checks it against the saved
coordinates). The TSD is not replayed (a replay would cost the run again): its state (the potential
and its past, the wake, ``aero_state``) is saved with the checkpoint and restored after the
structure's replay, whose records then carry the structure's own (the modal structure's accepted d, v;
the nonlinear structure's final load guess and hinge moments) and each step's generalised aerodynamic force.
``fingerprint`` guards against resuming with another model, flow or FCS (it hashes the contents of
the FOM and structural files and the FCS's design hash), ``run_id`` against resuming into the HDF5
file of another run (:class:`~.output.RunRecord` checks it).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..fileio import atomic_write
from ..inputs import npz_headers

#: The fields of a checkpoint (module docstring).
FIELDS = (
    "fingerprint",
    "run_id",
    "step",
    "d0",
    "history",
    "q",
    "qdot",
    "qddot",
    "f_aero",
    "f_prev",
    "hinge_last",
    "hold",
    "sample",
    "fcs_state",
)


def checkpoint_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".ckpt.npz")


def save_checkpoint(path: Path, **fields) -> None:
    with atomic_write(path, "wb") as handle:
        np.savez(handle, **{k: np.asarray(v) for k, v in fields.items()})


def load_checkpoint(path: Path, fingerprint: str) -> dict:
    """The fields of the checkpoint at ``path`` (every field of :data:`FIELDS`), refused unless it is whole and of
    the model, flow and FCS of ``fingerprint``."""
    if not path.is_file():
        raise ConfigError(f"no checkpoint {str(path)!r} to resume from", field="--resume")
    declared = npz_headers(path, error=ConfigError)
    missing = [name for name in FIELDS if name not in declared]
    if missing:
        raise ConfigError(f"not a checkpoint of asefcs fom: no field {missing[0]!r}", file=str(path), field="--resume")
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise ConfigError(f"truncated or corrupt checkpoint ({type(exc).__name__}: {exc})", file=str(path), field="--resume") from None
    if str(fields["fingerprint"]) != fingerprint:
        raise ConfigError(
            "the checkpoint belongs to another model, flow or FCS; expected the same arguments as the interrupted run",
            file=str(path),
            field="--resume",
        )
    return fields
