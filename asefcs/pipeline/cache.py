"""The stage cache of a run: each stage's output keyed by a hash of its inputs, under the run's output dir.

The key of a stage is the SHA-256 of the canonical JSON of its inputs: the stage name, the asefcs
version and the fingerprint of its code (:func:`code_fingerprint`), its resolved settings, the shared sections it reads, the digest its check gave (content the
settings only name, such as the ROM's arrays) and the keys of its upstream stages, so a change
anywhere upstream changes every key downstream of it and nothing else.

Layout: ``OUT/cache/<stage>/<key>/`` holds the stage's files and ``output.json`` (the key's inputs, the
result, the file names with the SHA-256 of each file's bytes, the compute time, and the SHA-256 of the
document itself). A stage runs in ``OUT/cache/<stage>/.tmp-*`` and the directory is renamed into place when
it has finished, ``output.json`` last, so an interrupted stage leaves nothing that looks complete.

A stored output is handed back only when it verifies: ``output.json`` reads and matches its own hash, and every
file it names is there with the recorded hash. Anything else (a truncated figure, an edited number, a
missing file) is a damaged entry: :meth:`StageCache.find` says what is wrong, and the runner recomputes the
stage and says so. Writers of one stage hold an exclusive lock (``OUT/cache/<stage>/.lock``) while they put a
directory in place and read it back, readers a shared one, so processes that run the same stage at once
neither fail nor see a half-replaced entry.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import resource
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..fileio import atomic_write, file_lock, file_sha256, jsonable, package_path, replace_directory, umask
from .stages import StageOutput, Upstream

OUTPUT = "output.json"
FORMAT = "asefcs-stage-output"


def canonical(value: Any) -> str:
    return json.dumps(jsonable(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def tree_fingerprint(root: Path) -> str:
    """SHA-256 of every file under ``root`` by relative path and bytes, byte-code caches left out."""
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """:func:`tree_fingerprint` of the installed asefcs package: its Python, templates, data and the compiled kernel.
    An edit or a rebuild without a new version number changes every key, so a cached output never outlives its code."""
    return tree_fingerprint(package_path())


def stage_key(stage: str, settings: dict, sections: dict, digest: str | None, upstream: dict[str, str]) -> tuple[str, dict]:
    """(key, key inputs) of a stage (module docstring)."""
    inputs = {
        "stage": stage,
        "asefcs": __version__,
        "code": code_fingerprint(),
        "settings": settings,
        "sections": sections,
        "digest": digest,
        "upstream": dict(sorted(upstream.items())),
    }
    return hashlib.sha256(canonical(inputs).encode()).hexdigest(), jsonable(inputs)


def array_digest(arrays: dict[str, Any]) -> str:
    """SHA-256 of named arrays and strings (dtype, shape and bytes), e.g. the fields of a ROM."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.asarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes() if a.dtype != object else canonical(a.tolist()).encode())
    return h.hexdigest()


@dataclass(frozen=True)
class CacheEntry:
    """A stored stage output: the :class:`~.stages.Upstream` view, and how long it took to compute."""

    upstream: Upstream
    compute_s: float
    passed: bool
    cached: bool
    #: CPU time of the computation (s): this process's threads and the programs it ran (cargo, rustc); None
    #: for an output stored before it was recorded.
    compute_cpu_s: float | None = None


def cpu_time() -> float:
    """CPU time so far (s): user + system of every thread of this process and of its ended children."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def document_sha256(document: dict) -> str:
    """SHA-256 of the canonical JSON of an ``output.json`` document without its own ``sha256`` field."""
    return hashlib.sha256(canonical({k: v for k, v in document.items() if k != "sha256"}).encode()).hexdigest()


class StageCache:
    """The stage outputs under ``root`` (``OUT/cache``)."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def directory(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    def _lock(self, stage: str, *, shared: bool = False):
        return file_lock(self.root / stage / ".lock", shared=shared)

    def lookup(self, stage: str, key: str) -> CacheEntry | None:
        """The stored output of ``stage`` under ``key`` if it verifies, else None."""
        return self.find(stage, key)[0]

    def find(self, stage: str, key: str) -> tuple[CacheEntry | None, str | None]:
        """(the verified output, None), (None, None) when nothing is stored, or (None, what is wrong) with a damaged one."""
        if not self.directory(stage, key).is_dir():
            return None, None
        with self._lock(stage, shared=True):
            return self._verified(stage, key)

    def _verified(self, stage: str, key: str) -> tuple[CacheEntry | None, str | None]:
        directory = self.directory(stage, key)
        if not directory.is_dir():
            return None, None
        try:
            data = json.loads((directory / OUTPUT).read_bytes().decode("utf-8"))
        except FileNotFoundError:
            return None, f"no {OUTPUT}"
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            return None, f"{OUTPUT} cannot be read ({type(exc).__name__})"
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("key") != key:
            return None, f"{OUTPUT} is not this stage's output"
        if data.get("sha256") != document_sha256(data):
            return None, f"{OUTPUT} was changed after it was written (its SHA-256 differs)"
        files, hashes = data.get("files"), data.get("sha256_files")
        if not isinstance(files, dict) or not isinstance(hashes, dict) or "result" not in data:
            return None, f"{OUTPUT} is not this stage's output"
        for name in files.values():
            path = directory / name
            if not path.is_file():
                return None, f"{name} is missing"
            if file_sha256(path) != hashes.get(name):
                return None, f"{name} was changed after it was written (its SHA-256 differs)"
        upstream = Upstream(stage, key, data["result"], files, directory)
        cpu = data.get("compute_cpu_s")
        return CacheEntry(upstream, float(data["compute_s"]), bool(data.get("passed", True)), True, cpu), None

    def compute(self, stage: str, key: str, key_inputs: dict, produce: Callable[[Path], StageOutput]) -> CacheEntry:
        """Run ``produce(directory)`` in a fresh directory and store it under ``key``, replacing what was there."""
        parent = self.root / stage
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{key[:12]}-", dir=parent))
        try:
            os.chmod(tmp, 0o777 & ~umask())
            start, start_cpu = time.perf_counter(), cpu_time()
            output = produce(tmp)
            compute_s, compute_cpu_s = time.perf_counter() - start, cpu_time() - start_cpu
            for label, name in output.files.items():
                if not (tmp / name).is_file():
                    raise FileNotFoundError(f"stage {stage}: declared file {label} ({name}) was not written")
            document = {
                "format": FORMAT,
                "stage": stage,
                "key": key,
                "inputs": key_inputs,
                "result": jsonable(output.result),
                "files": dict(output.files),
                "sha256_files": {name: file_sha256(tmp / name) for name in output.files.values()},
                "passed": output.passed,
                "compute_s": compute_s,
                "compute_cpu_s": compute_cpu_s,
            }
            document = json.loads(canonical(document))
            document["sha256"] = document_sha256(document)
            with atomic_write(tmp / OUTPUT, "w") as handle:
                json.dump(document, handle, indent=1, allow_nan=False)
            with self._lock(stage):
                replace_directory(self.directory(stage, key), tmp)
                entry, problem = self._verified(stage, key)
            if entry is None:
                raise OSError(f"{self.directory(stage, key)}: stored stage output cannot be read back ({problem})")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return CacheEntry(entry.upstream, entry.compute_s, entry.passed, False, entry.compute_cpu_s)
