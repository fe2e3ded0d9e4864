"""Robustness of the default controller on the five seed tasks under disturbances.

The five seed tasks (O->A, O->B, O->C and the tour O->A->B->C->O, shortest;
O->A fastest) each run ``--runs`` times under seeded wheel slip and pose
noise (default ``slip=0.05,pose=0.05/0.5deg``, the goal's conditions), through
the sweep's executor (a local pool of ``--workers``), with the default
controller, the ``previous`` default (no slip detection, no pose filter, no
goal moved off the floor's edge) and, if asked, the ``slip-aware`` one
(``PursuitParams.slip_margin`` = the slip fraction from the start). Prints, per task and controller, the figures of
:func:`arcpath.montecarlo.robustness` and the end reasons, the price in time
(the median and the worst simulated time of the disturbed runs that reached
the goal against an undisturbed run of the same controller and task, in the
same sweep), then the overall clean fraction against the goal of 99 % and
the median time ratio. ``--json FILE`` writes them.

Wall-clock-free: the figures depend only on the seeds. There are no
pass/fail assertions.

Run: ``.venv/bin/python bench/robustness.py [--runs 20] [--seed 1] [--workers 2]``
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

__all__ = ["GOAL", "TASKS", "main"]

#: The goal: the fraction of clean runs over the five seed tasks.
GOAL = 0.99

#: The five seed tasks: (name, route, objective).
TASKS = (
    ("O->A", ("O", "A"), "length"),
    ("O->B", ("O", "B"), "length"),
    ("O->C", ("O", "C"), "length"),
    ("tour", ("O", "A", "B", "C", "O"), "length"),
    ("O->A fastest", ("O", "A"), "time"),
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="runs per task and controller (default 20)")
    ap.add_argument("--seed", type=int, default=1, help="master seed (default 1)")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    ap.add_argument("--disturb", default="slip=0.05,pose=0.05/0.5deg", help="the disturbance (default: the goal's)")
    ap.add_argument(
        "--controllers",
        default="default,previous",
        help="which controllers (comma-separated: default, previous, slip-aware; default: default,previous)",
    )
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    import statistics

    from arcpath.montecarlo import monte_carlo_cases, robustness
    from arcpath.scenes import bundled_scene_path
    from arcpath.sim.disturb import parse_disturbance
    from arcpath.sweep import run_sweep
    from arcpath.sweep.cases import Case

    disturbance = parse_disturbance(args.disturb)
    scene_file = bundled_scene_path()
    text = scene_file.read_text(encoding="utf-8")
    controllers = {
        "default": {},
        # the default controller before issue 16: trusts its wheels, steers by the pose seen, drives into the corner
        "previous": {"slip_allowance": 0.0, "pose_filter": False, "edge_margin": 0.0},
        "slip-aware": {"slip_margin": min(disturbance.slip, 0.49)},
    }
    chosen = [c for c in args.controllers.split(",") if c]
    print(
        f"disturbance {disturbance.spec()}, {args.runs} runs per task, master seed {args.seed}, {args.workers} workers"
    )
    out: dict = {"disturbance": disturbance.spec(), "runs_per_task": args.runs, "seed": args.seed, "goal": GOAL}
    for name in chosen:
        pursuit = controllers[name]
        total = clean = 0
        per_task = {}
        ratios: list[float] = []
        print(f"\ncontroller: {name} {pursuit or ''}")
        for k, (task, route, objective) in enumerate(TASKS):
            cases = monte_carlo_cases(
                str(scene_file),
                route,
                disturbance,
                args.runs,
                args.seed + 1000 * k,
                objective=objective,
                scene_text=text,
                pursuit=pursuit,
            )
            base = Case(str(scene_file), route, objective, dict(pursuit), id="undisturbed", scene_text=text)
            *rows, base_row = run_sweep([*cases, base], workers=args.workers)
            fig = robustness(rows)
            times = [r["sim_time"] for r in rows if r["status"] == "ok" and r["reached_goal"]]
            t0 = base_row["sim_time"] if base_row["status"] == "ok" else None
            task_ratios = [t / t0 for t in times] if t0 else []
            ratios += task_ratios
            ends = collections.Counter(r["end_reason"] or r["status"] for r in rows)
            n_clean = round(fig["clean"] * fig["runs"])
            total += fig["runs"]
            clean += n_clean
            worst = fig["min_clearance"]["worst"]
            p01 = fig["min_clearance"]["p01"]
            print(
                f"  {task:13s} clean {n_clean:3d}/{fig['runs']:<3d} ({100 * fig['clean']:5.1f} %)  "
                f"min clearance worst {worst:.3f} u, p01 {p01:.3f} u  "
                f"max tracking {fig['max_tracking_error']:.3f} u  "
                f"rollovers {fig['rollovers']}  collisions {fig['collisions']}  ends {dict(ends)}",
                flush=True,
            )
            if task_ratios:
                print(
                    f"  {'':13s} time: median {statistics.median(times):.2f} s, worst {max(times):.2f} s, "
                    f"undisturbed {t0:.2f} s (x{statistics.median(task_ratios):.3f} median, "
                    f"x{max(task_ratios):.3f} worst)",
                    flush=True,
                )
            timing = {
                "undisturbed_time": t0,
                "median_time": statistics.median(times) if times else None,
                "worst_time": max(times) if times else None,
                "median_ratio": statistics.median(task_ratios) if task_ratios else None,
            }
            per_task[task] = {**fig, "ends": dict(ends), **timing}
        frac = clean / total if total else 0.0
        verdict = "meets" if frac >= GOAL else "misses"
        print(f"  all five tasks: {clean}/{total} clean = {100 * frac:.1f} % ({verdict} the {100 * GOAL:.0f} % goal)")
        med = statistics.median(ratios) if ratios else None
        if med is not None:
            print(f"  time against undisturbed: x{med:.3f} median over the runs that reached the goal")
        out[name] = {"pursuit": pursuit, "clean": frac, "median_time_ratio": med, "tasks": per_task}
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
