"""How fast ``arcpath plan`` is on this machine.

Measures, in one run so the figures are comparable:

* the whole process ``arcpath plan --route O B --json`` (wall time, subprocess),
  and likewise the seed tour, the fastest O->A and the ant colony on O->B,
  next to the bare interpreter start ``python -c pass`` as a baseline and a
  process that only imports the CLI, which splits it into start, imports and work;
* the planning call once the scene is loaded: ``Planner(scene).plan(...)``
  cold (a fresh ``Planner`` each time, so the tangent graph is built every
  time) and warm (one ``Planner`` reused, graph already built), plus the graph
  build alone. Both calls include the independent path check, as the CLI does.

Prints a markdown table with the targets (whole process < 1 s, the tour < 3 s,
the ant colony < 2 s, planning call < 50 ms). Times are wall-clock and depend on the load of this (shared) machine,
shown as the load average; there are no pass/fail assertions.

Run: ``.venv/bin/python bench/plan_speed.py [--process-runs 7] [--call-runs 30]``
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Timing", "main", "time_call", "time_processes"]

REPO = Path(__file__).resolve().parents[1]
#: Whole-process target (s).
PROCESS_TARGET_S = 1.0
#: Planning-call target (s).
CALL_TARGET_S = 0.050
#: Whole-process target for the seed tour O->A->B->C->O (s).
TOUR_TARGET_S = 3.0
#: Whole-process target for the ant colony on O->B with default parameters (s).
ACO_TARGET_S = 2.0


@dataclass(frozen=True, slots=True)
class Timing:
    """Wall times (s) of repeated runs of one thing."""

    label: str
    times_s: tuple[float, ...]

    @property
    def median_s(self) -> float:
        return statistics.median(self.times_s)

    @property
    def min_s(self) -> float:
        return min(self.times_s)

    @property
    def max_s(self) -> float:
        return max(self.times_s)


def _arcpath_command() -> list[str]:
    script = Path(sys.executable).with_name("arcpath")
    return [str(script)] if script.exists() else [sys.executable, "-m", "arcpath"]


def time_processes(commands: Sequence[tuple[str, Sequence[str]]], runs: int, *, warmup: int = 1) -> list[Timing]:
    """Wall times (s) of ``runs`` runs of each ``(label, argv)`` process.

    The commands take turns, round by round, so a change in the machine's load
    hits them alike and their ratios stay meaningful; ``warmup`` unrecorded
    rounds come first (bytecode and file cache warm). Fails loudly if a
    process does.
    """
    times: list[list[float]] = [[] for _ in commands]
    for k in range(warmup + runs):
        for slot, (_, argv) in zip(times, commands):
            t0 = time.perf_counter()
            res = subprocess.run(list(argv), check=False, cwd=REPO, capture_output=True, text=True)
            dt = time.perf_counter() - t0
            if res.returncode != 0:
                raise SystemExit(f"{' '.join(argv)} failed ({res.returncode}): {res.stderr.strip()}")
            if k >= warmup:
                slot.append(dt)
    return [Timing(label, tuple(t)) for (label, _), t in zip(commands, times)]


def time_call(label: str, fn: Callable[[], object], runs: int) -> Timing:
    """Wall time (s) of ``runs`` calls of ``fn`` (time.perf_counter)."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return Timing(label, tuple(times))


def _ms(x: float) -> str:
    return f"{1000 * x:.1f} ms"


def _row(t: Timing, target: str, ok: bool | None) -> str:
    verdict = "" if ok is None else ("yes" if ok else "**no**")
    return (
        f"| {t.label} | {len(t.times_s)} | {_ms(t.median_s)} | {_ms(t.min_s)} | {_ms(t.max_s)} | {target} | {verdict} |"
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--process-runs", type=int, default=7, help="whole-process runs (default 7)")
    ap.add_argument("--call-runs", type=int, default=30, help="planning-call runs, each of cold and warm (default 30)")
    ap.add_argument("--route", nargs=2, default=["O", "B"], metavar="POINT", help="route (default: O B)")
    args = ap.parse_args(argv)
    if args.process_runs < 1 or args.call_runs < 1:
        ap.error("run counts must be >= 1")

    from report import cpu_count_text, cpu_model, load_average

    from arcpath.commands.common import DEFAULT_SCENE, resolve_route
    from arcpath.planner.graph import build_graph
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene

    # Whole process, with the bare interpreter start and a CLI-import-only process in the same rounds.
    baseline, imports, process, tour, fastest, colony = time_processes(
        [
            ("`python -c pass` (baseline)", [sys.executable, "-c", "pass"]),
            (
                "`python -c` importing the CLI (`build_parser()`)",
                [sys.executable, "-c", "from arcpath.cli import build_parser; build_parser()"],
            ),
            (
                f"`arcpath plan --route {' '.join(args.route)} --json`",
                [*_arcpath_command(), "plan", "--route", *args.route, "--json"],
            ),
            (
                "`arcpath plan --route O A B C O --json` (seed tour)",
                [*_arcpath_command(), "plan", "--route", "O", "A", "B", "C", "O", "--json"],
            ),
            (
                "`arcpath plan --route O A --objective time --json` (fastest O→A)",
                [*_arcpath_command(), "plan", "--route", "O", "A", "--objective", "time", "--json"],
            ),
            (
                "`arcpath plan --route O B --method aco --json` (ant colony, defaults)",
                [*_arcpath_command(), "plan", "--route", "O", "B", "--method", "aco", "--json"],
            ),
        ],
        args.process_runs,
    )

    # The planning call, scene loaded.
    scene = load_scene(DEFAULT_SCENE)
    labels, points = resolve_route(scene, args.route)
    length = Planner(scene).plan(points, labels=labels).length  # also imports everything once
    cold = time_call(
        "`Planner(scene).plan()` cold (graph built)", lambda: Planner(scene).plan(points, labels=labels), args.call_runs
    )
    planner = Planner(scene)
    planner.plan(points, labels=labels)
    warm = time_call(
        "`planner.plan()` warm (graph reused)", lambda: planner.plan(points, labels=labels), args.call_runs
    )
    graph = time_call("`build_graph(scene)` alone", lambda: build_graph(scene), args.call_runs)

    cpus = cpu_count_text()
    load = load_average()
    print(f"## arcpath plan speed ({scene.name}, route {' -> '.join(labels)}, length {length:.4f} u)\n")
    print(f"- CPUs: {cpus}; load average (1, 5, 15 min): {load}")
    print(f"- Python {platform.python_version()} ({platform.python_implementation()}), {platform.platform()}")
    print(f"- {cpu_model()}\n")
    print("| measure | runs | median | min | max | target | met |")
    print("|---|---:|---:|---:|---:|---|---|")
    print(_row(baseline, "", None))
    print(_row(imports, "", None))
    print(_row(process, f"< {PROCESS_TARGET_S:g} s", process.median_s < PROCESS_TARGET_S))
    print(_row(tour, f"< {TOUR_TARGET_S:g} s", tour.median_s < TOUR_TARGET_S))
    print(_row(fastest, f"< {PROCESS_TARGET_S:g} s", fastest.median_s < PROCESS_TARGET_S))
    print(_row(colony, f"< {ACO_TARGET_S:g} s", colony.median_s < ACO_TARGET_S))
    print(_row(cold, f"< {_ms(CALL_TARGET_S)}", cold.median_s < CALL_TARGET_S))
    print(_row(warm, f"< {_ms(CALL_TARGET_S)}", warm.median_s < CALL_TARGET_S))
    print(_row(graph, "", None))
    print()
    print(
        f"Whole process = {process.median_s / baseline.median_s:.1f} x the bare interpreter start. "
        f"Of its median {_ms(process.median_s)}: interpreter {_ms(baseline.median_s)}, "
        f"imports {_ms(imports.median_s - baseline.median_s)}, "
        f"scene load + planning + check + JSON {_ms(process.median_s - imports.median_s)}."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
