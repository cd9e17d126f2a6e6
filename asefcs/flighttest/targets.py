"""The flight test of a design with several target modes (a MIMO design, docs/mimo.md): one pair of FOM flights per
target mode, each started in that mode's shape.

ERA identifies a mode well only where the response holds it: a start in the first target's shape (the paper's FOM
run, :func:`asefcs.flighttest.flight.fly`) barely excites the others. So every target mode gets its own flights
without and with the compiled FCS from its own shape, and its damping is identified there, FOM against ROM. The
numbers of the first flight are the flight test's (amplitudes of every fed-back signal, every surface's activity,
the target's damping); ``targets`` adds one record per target mode with its own flight's identified damping and
amplitudes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from .flight import TargetMode, fly


@dataclass(frozen=True)
class FlightTarget:
    """A target mode of the design: its aeroelastic ``mode`` number, ``structural_mode`` name and predicted poles."""

    mode: int
    structural_mode: str
    poles: TargetMode


def fly_targets(model, system, fcs, library, targets: Sequence[FlightTarget], *, progress=lambda done, total, what: None, **flight):
    """The flights of the module docstring; ``flight`` the keyword arguments of :func:`~.flight.fly` but
    ``structural_mode``. Returns the first target's :class:`FlightTest` with ``numbers["targets"]`` added."""
    tests = []
    for k, target in enumerate(targets):

        def told(done, total, what, k=k, mode=target.mode):
            progress(k * total + done, len(targets) * total, f"{what} (target mode {mode}, {k + 1} of {len(targets)})")

        tests.append(fly(model, system, fcs, library, target.poles, structural_mode=target.structural_mode, progress=told, **flight))
    records = [
        {
            "mode": target.mode,
            "structural_mode": target.structural_mode,
            "ic_structural_mode": test.numbers["ic_structural_mode"],
            "damping": test.numbers["damping"],
            "oscillation": test.numbers["oscillation"],
            "fed_back_signals": test.numbers["fed_back_signals"],
            "correlation": test.numbers["correlation"],
        }
        for target, test in zip(targets, tests)
    ]
    first = tests[0]
    return replace(first, numbers={**first.numbers, "targets": records})
