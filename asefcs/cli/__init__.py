"""The ``asefcs`` command line: one sub-command per stage of DESIGN.md's data flow.

Each sub-command lives in its own module of this package with ``register(subparsers)``. Errors are
handled here, in one place, and printed as one line without a traceback: a user error, a refusal of
the kernel or a failed build of generated code exits with status 2, a computation that could not
finish (a diverged FOM run) with 1, an interrupt (Ctrl-C, SIGINT) with 130, whenever it comes: while
the modules load (this module imports only the standard library; :func:`main` holds SIGINT back while it
loads the rest, :func:`sigint_held`), while the arguments are parsed, or during the run. An interrupt while the kernel is busy in one long call (a
static equilibrium of a large lattice) takes effect when that call returns to Python.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import math
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator

#: Sub-command modules, in the order of the data flow.
COMMANDS: tuple[str, ...] = (
    "analyze",
    "modes",
    "flutter",
    "design",
    "mimo",
    "simulate",
    "codegen",
    "verify",
    "static",
    "fom",
    "rombuild",
    "envelope",
    "run",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="asefcs", description="Aeroservoelastic ROM analysis and flight-control toolchain.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    for command in sub.choices.values():
        add_limit_arguments(command)
    return parser


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that raise the input limits of :class:`asefcs.inputs.Limits` (every sub-command has them)."""
    from ..inputs import LIMIT_OPTIONS, Limits

    defaults = Limits()
    group = parser.add_argument_group("input limits (refused before allocation)")
    for name, option in LIMIT_OPTIONS.items():
        kind = int if isinstance(getattr(defaults, name), int) else float
        group.add_argument(option, type=positive(kind), metavar="N", help=f"default {getattr(defaults, name):g}")


def positive(kind: type) -> Callable[[str], float]:
    """An argparse type: a positive finite number of ``kind`` (int or float)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}") from None
        if not 0 < value < math.inf:
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}")
        return value

    return parse


@contextlib.contextmanager
def sigint_held() -> Iterator[None]:
    """SIGINT held back (``pthread_sigmask``) while the modules load: an interrupt in an extension module's import can
    become an ImportError or make Python end by the signal whatever the handler returned; held, it arrives as a
    KeyboardInterrupt once they have loaded."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


class _Interrupts:
    """SIGINT as KeyboardInterrupt, wherever it lands. Python drops an exception raised in a finalizer (a weakref
    callback, ``__del__``) after printing it: an interrupt that arrives there would be lost, and the command would run
    on to exit 0 with a traceback on stderr. The handler records each interrupt; the unraisable hook silences a
    dropped KeyboardInterrupt and delivers SIGINT again from a thread, so that it lands in the program; and a command
    that returns after an interrupt all the same ends with 130. An inherited SIG_IGN (a background job) is kept."""

    def __init__(self):
        self.seen = False
        self._previous = None

    def __enter__(self) -> _Interrupts:
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            sys.unraisablehook = self._hook

    def _handle(self, signum, frame) -> None:
        self.seen = True
        raise KeyboardInterrupt

    def _unraisable(self, unraisable) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            threading.Timer(0.01, os.kill, (os.getpid(), signal.SIGINT)).start()
            return
        self._hook(unraisable)


def main(argv: list[str] | None = None) -> int:
    with _Interrupts() as interrupts:
        return _main(argv, interrupts)


def _main(argv: list[str] | None, interrupts: _Interrupts) -> int:
    command = "asefcs"
    try:
        with sigint_held():
            from ..errors import BuildError, KernelError, RunFailure, UserError
            from ..inputs import LIMIT_OPTIONS, use_limits

            parser = build_parser()
        args = parser.parse_args(argv)
        command = f"asefcs {args.command}"
        try:
            with use_limits(**{name: getattr(args, name) for name in LIMIT_OPTIONS}):
                status = int(args.run(args) or 0)
            if interrupts.seen:
                raise KeyboardInterrupt
            return status
        except (UserError, KernelError, BuildError) as error:
            print(f"{command}: error: {error}", file=sys.stderr)
            return 2
        except RunFailure as error:
            print(f"{command}: {error}", file=sys.stderr)
            return 1
    except KeyboardInterrupt:
        print(f"{command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
