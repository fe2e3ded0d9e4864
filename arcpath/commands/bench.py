"""``arcpath bench``: run the benchmarks (``bench/run.py``) and write ``docs/benchmarks.md``.

A thin wrapper: the options live here so both entry points share them, the
work is ``run_bench`` in ``bench/run.py`` of the source tree.
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

from arcpath.commands.common import positive_number, whole_number
from arcpath.planner.errors import UnsupportedError

__all__ = ["REPO", "SECTIONS", "add_arguments", "add_parser", "run"]

#: The source tree (``bench/`` and ``docs/`` live here, not in the installed package).
REPO = Path(__file__).resolve().parents[2]
#: The benchmark sections, in report order.
SECTIONS = ("ompl", "visgraph", "aco", "scaling", "sim")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The benchmark options (shared by ``arcpath bench`` and ``python bench/run.py``)."""
    p.add_argument(
        "--sections",
        nargs="+",
        choices=SECTIONS,
        default=list(SECTIONS),
        metavar="SECTION",
        help=f"sections to run (default: all of {', '.join(SECTIONS)})",
    )
    p.add_argument("--out", help="report to write (default docs/benchmarks.md; '-' writes none)")
    p.add_argument("--plot", help="scaling plot to write (default docs/scaling.png; '-' writes none)")
    p.add_argument(
        "--ompl-budgets",
        nargs="+",
        type=positive_number(),
        default=[1.0, 5.0],
        metavar="S",
        help="OMPL time budgets in s (default 1 5)",
    )
    p.add_argument("--ompl-seeds", type=whole_number, default=5, help="OMPL runs per budget and planner (default 5)")
    p.add_argument(
        "--peer-timeout",
        type=positive_number(),
        default=120.0,
        metavar="S",
        help="stop a visibility-graph peer after this many s on one scene (default 120)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a fast smoke run on tiny settings; writes no files unless --out/--plot are given",
    )


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="run the benchmarks, write docs/benchmarks.md",
        description="Run arcpath's benchmarks against its peers and write docs/benchmarks.md.",
    )
    add_arguments(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    script = REPO / "bench" / "run.py"
    if not script.is_file():
        raise UnsupportedError(f"arcpath bench needs the source tree: {script} not found")
    spec = importlib.util.spec_from_file_location("arcpath_bench_run", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return int(module.run_bench(args))
