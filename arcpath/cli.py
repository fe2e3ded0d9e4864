"""The ``arcpath`` command: a thin layer over the library API.

Each subcommand lives in ``arcpath/commands/<name>.py`` and exposes
``add_parser(subparsers)`` and ``run(args) -> int``. Errors arcpath raises on
purpose become one line on stderr and their exit code; anything else is a bug
and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from collections.abc import MutableMapping, Sequence
from typing import Any, NoReturn

from arcpath.planner.errors import EXIT_INPUT, ArcpathError

__all__ = ["COMMANDS", "EXIT_INTERRUPTED", "exit_at_once", "main", "single_threaded_blas"]

COMMANDS = ("plan", "simulate", "replay", "demo", "scene", "bench", "sweep", "fleet")


#: A route point such as ``-50,20`` or ``-.5,3`` starts with a dash, like an option.
_NEGATIVE_POINT = re.compile(r"^-\d+$|^-\d*\.\d+$|^-\d*\.?\d*(e[-+]?\d+)?,")


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse reads a token as a negative number, not an option, when this
        # pattern matches it (and the parser has no option that looks like one);
        # widening it to "x,y" points lets `--route -50,20 O` parse as written.
        self._negative_number_matcher = _NEGATIVE_POINT

    def error(self, message: str) -> NoReturn:  # one line, exit 2, like every input error
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="arcpath", description="Exact line-arc path planning and simulation for mobile robots.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"arcpath.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name == f"arcpath.commands.{name}":
                continue  # not built yet
            raise
        module.add_parser(sub)
    return parser


#: Exit code of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130


def exit_at_once(code: int) -> NoReturn:
    """End the process now with ``code``: flush stdout and stderr, then
    ``os._exit``, skipping the interpreter's teardown.

    After Ctrl-C the command has already closed what it wrote (the partial
    recording is finalised and renamed, the message printed); what is left is
    the teardown of the loaded native libraries, which alone takes 0.4-2 s
    with rerun loaded (rerun's Rust side; measured from the last Python line
    to the process's exit) and would break the promise to stop within a second.
    """
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def single_threaded_blas(environ: MutableMapping[str, str]) -> None:
    """Ask OpenBLAS (NumPy's and SciPy's) for one thread, unless ``environ``
    already says how many (``OPENBLAS_NUM_THREADS``); read when the library
    loads, so call it before NumPy is imported.

    arcpath's linear algebra is tiny (2-vectors, a few dozen placements), and
    the pool's threads cost the command line 0.15-0.2 s of CPU time at
    start-up alone, spinning while NumPy and SciPy load (measured on the seed
    tour: 0.58 s -> 0.38 s CPU to import both on 2 cores); the refinement's
    SLSQP already runs on one thread (:func:`planner.refine.refine_stops`).
    Only the process's own command line sets it (:func:`main` with ``argv``
    None), not library callers.
    """
    environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (None: this process's own) and return its exit code.

    Run as the process's command line (``argv`` None: the ``arcpath`` script,
    ``python -m arcpath``), an interrupted command ends the process at once
    (:func:`exit_at_once`) instead of returning.
    """
    if argv is None:
        single_threaded_blas(os.environ)
    rc = _run(argv)
    if rc == EXIT_INTERRUPTED and argv is None:
        exit_at_once(rc)
    return rc


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.run(args))
    except ArcpathError as err:
        print(f"arcpath {args.command}: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"arcpath {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader (``| head``) went away: stop quietly, as other tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
