"""Random walkers on the seed floor: the goal figures of issue 25.

The seed task (``--route``, default O -> A, shortest) runs ``--runs`` times
(default 100, the goal's), each with ``--walkers`` (default 5) seeded random
walkers (:mod:`arcpath.sim.walkers`; the seed floor has no ``[sensor]``, so the
robot carries the default one), plus one run without walkers as the baseline,
through the sweep's executor (a local pool of ``--workers``), as
``arcpath simulate --walkers N --runs K`` does. Prints the figures of
:func:`arcpath.montecarlo.walker_figures` against the goals:

* >= 99 % clean runs (goal reached, no contact with a walker while moving);
* zero contacts with a walker while moving, in every run;
* the worst closest approach to a walker (surface to surface, u);
* replan latency p99 < 50 ms on the seed floor (from the runs' replans; "n/a"
  while the robot does not replan);
* the time lost against the baseline run.

``--json FILE`` writes them. The figures depend only on the seeds, except the
replan latency (wall clock). There are no pass/fail assertions.

Run: ``.venv/bin/python bench/online.py [--runs 100] [--walkers 5] [--seed 1] [--workers 2]``
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

__all__ = ["CLEAN_GOAL", "LATENCY_GOAL_MS", "main"]

#: The goal: the fraction of clean runs with walkers on the seed floor.
CLEAN_GOAL = 0.99
#: The goal: replan latency p99 on the seed floor (ms).
LATENCY_GOAL_MS = 50.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100, help="runs with walkers (default 100, the goal's)")
    ap.add_argument("--walkers", type=int, default=5, help="walkers per run (default 5)")
    ap.add_argument("--seed", type=int, default=1, help="master seed (default 1)")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    ap.add_argument("--route", nargs="+", default=["O", "A"], help="the task's route points (default O A)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    from arcpath.montecarlo import walker_cases, walker_figures, walker_lines
    from arcpath.progress import ProgressBar
    from arcpath.scenes import bundled_scene_path
    from arcpath.sweep import run_sweep

    scene_file = bundled_scene_path()
    cases = walker_cases(
        str(scene_file),
        args.route,
        args.walkers,
        args.runs,
        args.seed,
        scene_text=scene_file.read_text(encoding="utf-8"),
    )
    print(
        f"seed floor, {' -> '.join(args.route)}: {args.walkers} walkers, {args.runs} runs (+1 baseline), "
        f"master seed {args.seed}, {args.workers} workers",
        flush=True,
    )
    wall0 = time.perf_counter()
    with ProgressBar("simulating", enabled=None) as bar:
        base_row, *rows = run_sweep(cases, workers=args.workers, progress=lambda done, total: bar(done / total))
    wall = time.perf_counter() - wall0
    fig = walker_figures(rows, base_row)
    ends = collections.Counter(r["end_reason"] or r["status"] for r in rows)
    print("\n".join(walker_lines(fig)))
    print(f"  ends: {dict(ends)}; wall time {wall:.0f} s")
    for r in [r for r in rows if r["status"] != "ok" or not r["clean"]][:5]:  # what went wrong, briefly
        print(f"  not clean: {r['case']}: {r['end_reason'] or r['status']}: {r['end_detail'] or r['error']}")
    n_clean = round(fig["clean"] * fig["runs"])
    verdict = "meets" if fig["clean"] >= CLEAN_GOAL else "misses"
    print(f"goal >= {100 * CLEAN_GOAL:.0f} % clean: {n_clean}/{fig['runs']} = {100 * fig['clean']:.1f} % ({verdict})")
    contacts = fig["mover_contacts"]
    print(f"goal zero contacts while moving: {contacts} ({'meets' if contacts == 0 else 'misses'})")
    p99 = fig["replan_ms"]["p99"]
    if p99 is None:
        print(f"goal replan p99 < {LATENCY_GOAL_MS:g} ms: n/a (no replans in these runs)")
    else:
        print(
            f"goal replan p99 < {LATENCY_GOAL_MS:g} ms: {p99:.1f} ms over {fig['replan_attempts']} plannings "
            f"({'meets' if p99 < LATENCY_GOAL_MS else 'misses'})"
        )
    if args.json:
        out = {
            "route": args.route,
            "walkers": args.walkers,
            "seed": args.seed,
            "goals": {"clean": CLEAN_GOAL, "replan_p99_ms": LATENCY_GOAL_MS},
            "ends": dict(ends),
            **fig,
        }
        Path(args.json).write_text(json.dumps(out, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
