"""Robustness of the default controller on the five seed tasks under disturbances.

The five seed tasks (O->A, O->B, O->C and the tour O->A->B->C->O, shortest;
O->A fastest) each run ``--runs`` times under seeded wheel slip and pose
noise (default ``slip=0.05,pose=0.05/0.5deg``, the goal's conditions), through
the sweep's executor (a local pool of ``--workers``), with the default
controller and with the slip-aware one (``PursuitParams.slip_margin`` =
the slip fraction). Prints, per task and controller, the figures of
:func:`arcpath.montecarlo.robustness` and the end reasons, then the overall
clean fraction against the goal of 99 %. ``--json FILE`` writes them.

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
    ap.add_argument("--controllers", default="default,slip-aware", help="which controllers (comma-separated)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    from arcpath.montecarlo import monte_carlo_cases, robustness
    from arcpath.scenes import bundled_scene_path
    from arcpath.sim.disturb import parse_disturbance
    from arcpath.sweep import run_sweep

    disturbance = parse_disturbance(args.disturb)
    scene_file = bundled_scene_path()
    text = scene_file.read_text(encoding="utf-8")
    controllers = {"default": {}, "slip-aware": {"slip_margin": min(disturbance.slip, 0.49)}}
    chosen = [c for c in args.controllers.split(",") if c]
    print(
        f"disturbance {disturbance.spec()}, {args.runs} runs per task, master seed {args.seed}, {args.workers} workers"
    )
    out: dict = {"disturbance": disturbance.spec(), "runs_per_task": args.runs, "seed": args.seed, "goal": GOAL}
    for name in chosen:
        pursuit = controllers[name]
        total = clean = 0
        per_task = {}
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
            rows = run_sweep(cases, workers=args.workers)
            fig = robustness(rows)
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
            per_task[task] = {**fig, "ends": dict(ends)}
        frac = clean / total if total else 0.0
        verdict = "meets" if frac >= GOAL else "misses"
        print(f"  all five tasks: {clean}/{total} clean = {100 * frac:.1f} % ({verdict} the {100 * GOAL:.0f} % goal)")
        out[name] = {"pursuit": pursuit, "clean": frac, "tasks": per_task}
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
