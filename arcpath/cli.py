"""The ``arcpath`` command: a thin layer over the library API.

Each subcommand lives in ``arcpath/commands/<name>.py`` and exposes
``add_parser(subparsers)`` and ``run(args) -> int``. Errors arcpath raises on
purpose become one line on stderr and their exit code; anything else is a bug
and keeps its traceback.
"""

from __future__ import annotations

import os

# The route refinement makes thousands of tiny L-BFGS-B steps; OpenBLAS's
# thread pool costs more than it saves on them. Set before NumPy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import sys  # noqa: E402
from typing import Sequence

from planner.errors import EXIT_INPUT, ArcpathError  # noqa: E402

__all__ = ["main", "COMMANDS"]

COMMANDS = ("plan", "simulate", "replay", "demo", "scene", "bench", "sweep")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every input error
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except ArcpathError as err:
        print(f"arcpath {args.command}: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"arcpath {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
