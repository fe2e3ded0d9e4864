"""``arcpath demo``: the seed paper's five tasks planned, simulated, recorded and tabled.

A thin layer over :func:`arcpath.demo.run_demo` on the bundled scene. Writes one
``.rrd`` and one PNG per task, ``results.md`` and ``results.json`` into
``--logs`` (default ``logs/`` under the working directory), shows a progress
bar per task on a terminal, and prints a summary of the results (a plain table
at most 100 columns wide; the full markdown table is in ``results.md``) to
stdout. Exit 0 when every run is clean, 4 when one is not (the tasks are
named on stderr), 2 when the logs directory cannot be written (before any
work), 130 on Ctrl-C (``results.json`` then says what was done).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Self

from arcpath.planner.errors import EXIT_OK, EXIT_RUN_NOT_CLEAN

from .common import DEFAULT_SCENE, load_scene_arg
from .simulate import DEFAULT_LOGS_DIR

if TYPE_CHECKING:
    from arcpath.progress import ProgressBar

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="plan and simulate the seed tasks; write recordings, figures and a results table",
        description="Plan and simulate the five seed tasks (O->A, O->B, O->C, the tour O->A->B->C->O, the fastest "
        "O->A) on the bundled scene; write one .rrd and one PNG per task, results.md and results.json, and print "
        "the results table. Exit 0: every run clean; 4: a run is not clean; 2: the logs directory is not writable.",
    )
    p.add_argument(
        "--logs",
        metavar="DIR",
        default=str(DEFAULT_LOGS_DIR),
        help=f"directory for the recordings, figures and results (default: {DEFAULT_LOGS_DIR}/)",
    )
    p.add_argument(
        "--no-fleet", action="store_true", help="skip the fleet task (8 robots on the seed floor, docs/fleet.md)"
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show a progress bar per task on stderr (default: only on a terminal)",
    )
    p.set_defaults(run=run)


class _TaskBars:
    """``callable(label, fraction)``: one :class:`ProgressBar` per task label, each closed when the next starts."""

    def __init__(self, enabled: bool | None) -> None:
        self.enabled = enabled
        self._label: str | None = None
        self._bar: ProgressBar | None = None

    def __call__(self, label: str, fraction: float) -> None:
        from arcpath.progress import ProgressBar

        if label != self._label:
            self.close()
            self._label = label
            self._bar = ProgressBar(label, enabled=self.enabled)
        assert self._bar is not None, "the current label's bar is open (opened above when the label changed)"
        self._bar(fraction)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run(args: argparse.Namespace) -> int:
    from arcpath.demo import check_logs_dir, run_demo

    logs = check_logs_dir(args.logs)  # before loading anything heavy
    scene = load_scene_arg(str(DEFAULT_SCENE))
    try:
        with _TaskBars(args.progress) as bars:
            report = run_demo(scene, logs, progress=bars)
    except KeyboardInterrupt as err:
        stopped = getattr(err, "demo_report", None)
        if stopped is None:
            print("arcpath demo: interrupted", file=sys.stderr)
        else:
            print(f"arcpath demo: {stopped.status_line()}; what was done is in {stopped.results_json}", file=sys.stderr)
        return 130
    except BaseException as err:
        stopped = getattr(err, "demo_report", None)
        if stopped is not None:
            print(f"arcpath demo: {stopped.status_line()}; see {stopped.results_json}", file=sys.stderr)
        raise
    print(report.summary_table())
    print(
        f"arcpath demo: {report.status_line()}; the full table is in {report.results_md} (and {report.results_json})",
        file=sys.stderr,
    )
    bad = report.not_clean
    if bad:
        for row in bad:
            print(f"arcpath demo: {row.task}: {row.failure}", file=sys.stderr)
        return EXIT_RUN_NOT_CLEAN
    if not args.no_fleet:
        from arcpath.demo import run_fleet_demo

        fleet = run_fleet_demo(logs)
        print(
            f"\nfleet: {len(fleet['robots'])} robots on {fleet['scene']}: makespan {fleet['makespan']:.1f} s "
            f"(lower bound {fleet['lower_bound']:.1f} s), min separation {fleet['min_separation']:.2f} u, "
            f"{fleet['robot_contacts']} robot contacts, clean {fleet['clean']}; planned in "
            f"{fleet['plan_wall_time']:.2f} s"
        )
        if not fleet["clean"]:
            print("arcpath demo: the fleet task was not clean (see fleet-cumcm2012.json)", file=sys.stderr)
            return EXIT_RUN_NOT_CLEAN
    return EXIT_OK
