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
import re  # noqa: E402
import sys  # noqa: E402
from typing import NoReturn, Sequence

from arcpath.planner.errors import EXIT_INPUT, ArcpathError  # noqa: E402

__all__ = ["COMMANDS", "main"]

COMMANDS = ("plan", "simulate", "replay", "demo", "scene", "bench", "sweep")


class _Parser(argparse.ArgumentParser):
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


#: A route point such as ``-50,20`` starts with a dash; argparse would take it for an option.
_NEGATIVE_POINT = re.compile(r"^-[0-9.]")


def _protect_points(argv: Sequence[str]) -> list[str]:
    # A leading space keeps argparse from reading the token as an option;
    # route points are parsed with surrounding spaces stripped.
    return [" " + a if _NEGATIVE_POINT.match(a) and "," in a else a for a in argv]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_protect_points(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.run(args))
    except ArcpathError as err:
        print(f"arcpath {args.command}: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"arcpath {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader (``| head``) went away: stop quietly, as other tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
