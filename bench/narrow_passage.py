"""Narrow passages and turns wider than the clearance (issue 12), measured.

Prints, in one run:

* a table of random narrow-passage floors (``planner.generate.narrow_passage_scene``:
  a tilted wall with one gap, sometimes a disc past it), for clearance <
  radius (3/10 and 5/30) and clearance = radius (3/3 and 5/5): the planner's
  length for S -> G, the witness's (``tests/witness.py``: the best checked
  route forced through a row of waypoints across the gap, then polished by a
  golden-section search), the gap (planner / witness - 1; negative: the
  planner is shorter) and the time each took;
* planning time on the seed floor at clearance 5 with radius 30 against
  clearance 5 with radius 5 (no rings), a fresh ``Planner`` per run (graph
  built each time), medians of ``--runs`` runs, and their ratio;
* the gain of the constrained refinement on random 60-obstacle floors
  (``random_scene``, clearance = radius = 10): the time objective on six
  legs per floor with ``RouteParams(constrained=False)`` (the all-or-nothing
  refinement before issue 12) and with it, how many legs gain and by how much.

Times are wall-clock on this shared machine (the load average is printed);
there are no pass/fail assertions.

Run: ``.venv/bin/python bench/narrow_passage.py [--floors 6] [--runs 3] [--gain-floors 8]
[--sections floors,seed,gain]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arcpath.planner.errors import NoPathError
from arcpath.planner.generate import NarrowPassageParams, RandomSceneParams, narrow_passage_scene, random_scene
from arcpath.planner.plan import Planner
from arcpath.planner.route import RouteParams
from arcpath.planner.scene_io import load_scene
from tests.witness import waypoint_witness

__all__ = ["main"]

SETTINGS = ((3.0, 10.0), (5.0, 30.0), (3.0, 3.0), (5.0, 5.0))
SEED_ROUTES = ("OA", "OB", "OC", "OABCO")


def _floor_rows(floors: int) -> None:
    print("## Narrow-passage floors: planner against the waypoint witness\n")
    print("| clearance | radius | floor | planner (u) | witness (u) | gap | planner time | witness time |")
    print("|---:|---:|---|---:|---:|---:|---:|---:|")
    summary = []
    for d, r in SETTINGS:
        gaps, times, missed = [], [], 0
        for seed in range(floors):
            scene = narrow_passage_scene(NarrowPassageParams(seed, d, r))
            start, goal = scene.point("S"), scene.point("G")
            t0 = time.perf_counter()
            try:
                length = Planner(scene).plan([start, goal]).length
            except NoPathError:
                length = math.inf
            t1 = time.perf_counter()
            witness = waypoint_witness(scene, start, goal)
            t2 = time.perf_counter()
            gap = length / witness.length - 1 if math.isfinite(witness.length) else math.nan
            if math.isfinite(witness.length) and not math.isfinite(length):
                missed += 1
            if math.isfinite(gap):
                gaps.append(gap)
            times.append(t1 - t0)
            print(
                f"| {d:g} | {r:g} | {scene.name} | {length:.4f} | {witness.length:.4f} | {100 * gap:+.4f} % "
                f"| {1000 * (t1 - t0):.0f} ms | {t2 - t1:.1f} s |"
            )
        median_gap = statistics.median(gaps) if gaps else math.nan
        summary.append((d, r, floors, missed, max(gaps, default=math.nan), median_gap, statistics.median(times)))
    print(
        "\n| clearance | radius | floors | planner found none where the witness did | worst gap | median gap "
        "| median planner time |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for d, r, n, missed, worst, med, t in summary:
        print(f"| {d:g} | {r:g} | {n} | {missed} | {100 * worst:+.4f} % | {100 * med:+.4f} % | {1000 * t:.0f} ms |")


def _seed_times(runs: int) -> None:
    base = load_scene(REPO / "scenes" / "cumcm2012.toml")
    print("\n## Seed floor: clearance 5 with radius 30 (rings) against radius 5 (none)\n")
    print("| route | objective | r = 30: length, time | r = 30 median | r = 5 median | ratio |")
    print("|---|---|---:|---:|---:|---:|")
    for objective in ("length", "time"):
        for route in SEED_ROUTES:
            medians = []
            result = None
            for radius in (30.0, 5.0):
                scene = base.with_changes(clearance=5.0, min_turn_radius=radius)
                points = [scene.point(n) for n in route]
                times = []
                for _ in range(runs):
                    t0 = time.perf_counter()
                    res = Planner(scene).plan(points, objective=objective)
                    times.append(time.perf_counter() - t0)
                    if radius == 30.0:
                        result = res
                medians.append(statistics.median(times))
            assert result is not None
            print(
                f"| {' '.join(route)} | {objective} | {result.length:.4f} u, {result.time:.3f} s "
                f"| {medians[0]:.2f} s | {medians[1]:.2f} s | {medians[0] / medians[1]:.1f}x |"
            )


def _refinement_gain(floors: int) -> None:
    print("\n## Constrained refinement against all-or-nothing, random 60-obstacle floors\n")
    print(
        "| clearance | radius | objective | legs | legs better | mean gain on those | largest gain "
        "| legs worse | median time without | median time with |"
    )
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    legs = ("OZ", "AB", "BC", "CA", "OA", "ZB")
    for d, r, objective in ((10.0, 10.0, "time"), (5.0, 15.0, "time"), (5.0, 15.0, "length")):
        gains, times = [], ([], [])
        for seed in range(floors):
            scene = random_scene(RandomSceneParams(60, seed, clearance=d, min_turn_radius=r))
            for leg in legs:
                points = [scene.point(n) for n in leg]
                found = []
                for k, constrained in enumerate((False, True)):
                    t0 = time.perf_counter()
                    try:
                        res = Planner(scene, RouteParams(constrained=constrained)).plan(points, objective=objective)
                    except NoPathError:
                        break
                    times[k].append(time.perf_counter() - t0)
                    found.append(res.time if objective == "time" else res.length)
                if len(found) == 2:
                    gains.append(1 - found[1] / found[0])
        better = [g for g in gains if g > 1e-9]
        worse = [g for g in gains if g < -1e-9]
        mean = statistics.mean(better) if better else 0.0
        print(
            f"| {d:g} | {r:g} | {objective} | {len(gains)} | {len(better)} | {100 * mean:.3f} % "
            f"| {100 * max(gains, default=0.0):.3f} % | {len(worse)} "
            f"| {statistics.median(times[0]):.2f} s | {statistics.median(times[1]):.2f} s |"
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--floors", type=int, default=6, help="random floors per clearance/radius setting")
    ap.add_argument("--runs", type=int, default=3, help="timed runs per seed-floor query")
    ap.add_argument("--gain-floors", type=int, default=8, help="random 60-obstacle floors for the refinement gain")
    ap.add_argument("--sections", default="floors,seed,gain", help="comma-separated: floors, seed, gain")
    args = ap.parse_args(argv)
    sections = set(args.sections.split(","))
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
    if "floors" in sections:
        _floor_rows(args.floors)
    if "seed" in sections:
        _seed_times(args.runs)
    if "gain" in sections:
        _refinement_gain(args.gain_floors)
    return 0


if __name__ == "__main__":
    sys.exit(main())
