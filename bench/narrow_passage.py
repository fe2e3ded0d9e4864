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

* ``rotations`` (issue 22): the issue's passage floors (``tests/manoeuvres.py``)
  at ``--angles`` seeded rotations each, and ``--passages`` random passages
  (``narrow_passage_scene``, clearance 3, radius 10, gap widths uniform from
  2 d to 2 r + 2 d) each turned by a seeded angle, planned in one run by the
  code of ``--before`` (default ``main``, unpacked with ``git archive``) and by
  this checkout, each in its own process: how many plan, their gap to the
  witness (a brute-force manoeuvre witness for the issue floors, the waypoint
  witness for the random passages; worked out once per floor by this
  checkout, turned with it and checked again there), the spread of one
  floor's lengths over its rotations, and the median planning time.

Times are wall-clock on this shared machine (the load average is printed);
there are no pass/fail assertions.

Run: ``.venv/bin/python bench/narrow_passage.py [--floors 6] [--runs 3] [--gain-floors 8]
[--angles 6] [--passages 12] [--before main] [--sections floors,seed,gain,rotations]``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(1, str(REPO / "bench"))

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


#: The issue floors of the ``rotations`` section: name -> (builder call, witness manoeuvres as
#: (anchor, ring, orient) per arc, per candidate list).
ISSUE_FLOORS = {
    "L-corridor, arms 7.5 and 11": ("l_corridor_floor(7.5)", None),
    "L-corridor, arms 6.5 and 11": ("l_corridor_floor(6.5)", None),
    "gap of 2d + 0.2 between two discs": (
        "disc_gap_floor()",
        [[((-4.1, 0.0), 6.0, 1.0), ((4.1, 0.0), 6.0, -1.0)]],
    ),
    "disc facing a corner across 2d": (
        "disc_corner_floor(0.0)",
        [[((0.0, 0.0), 7.0, 1.0), ((8.0, 0.0), 5.0, -1.0)]],
    ),
    "disc facing a corner across 2d + 0.1": (
        "disc_corner_floor(0.1)",
        [[((0.0, 0.0), 7.0, 1.0), ((8.1, 0.0), 5.0, -1.0)]],
    ),
    "U-turn in a bay 2r + 1 wide (S W E)": (
        "bay_floor()",
        [[((0.0, 57.0), 10.0, -1.0), ((13.5, 0.0), 7.0, 1.0)]],
    ),
    "oblique door": (
        "door_floor()",
        [[(c, 7.0, o)] for c in ((-4.5, 0.0), (4.5, 0.0), (4.5, 4.0), (-4.5, 4.0)) for o in (1.0, -1.0)],
    ),
}

_WORKER = """
import json, math, sys, time
sys.path.append(sys.argv[1])
from tests.manoeuvres import *  # noqa: F403
from tests.manoeuvres import Floor, turned
from arcpath.planner.errors import NoPathError
from arcpath.planner.generate import NarrowPassageParams, narrow_passage_scene
from arcpath.planner.plan import Planner
for line in sys.stdin:
    case = json.loads(line)
    if case["kind"] == "issue":
        floor = eval(case["build"])
    else:
        scene = narrow_passage_scene(NarrowPassageParams(case["seed"], 3.0, 10.0, gap=tuple(case["gap"])))
        floor = Floor(scene, (scene.point("S"), scene.point("G")))
    f = turned(floor, case["angle"])
    t0 = time.perf_counter()
    try:
        length = Planner(f.scene).plan(list(f.route)).length
    except NoPathError:
        length = math.inf
    print(json.dumps({"length": length, "time": time.perf_counter() - t0}), flush=True)
"""


def _rotation_cases(angles: int, passages: int) -> list[dict]:
    import numpy as np

    rng = np.random.default_rng(22)
    cases = []
    for name, (build, _) in ISSUE_FLOORS.items():
        turns = [math.radians(22.5), 0.6] + [float(a) for a in rng.uniform(0, 2 * math.pi, max(angles - 2, 0))]
        for a in turns[:angles]:
            cases.append({"kind": "issue", "name": name, "build": build, "angle": a})
    for k in range(passages):
        width = float(rng.uniform(6.0, 26.0))
        cases.append(
            {
                "kind": "passage",
                "name": "random passages, width 2d to 2r + 2d",
                "seed": 100 + k,
                "gap": [width, width],
                "angle": float(rng.uniform(0, 2 * math.pi)),
            }
        )
    return cases


def _run_cases(site: Path | None, cases: list[dict]) -> list[dict]:
    env = dict(os.environ)
    if site is not None:
        env["PYTHONPATH"] = str(site)
    out = subprocess.run(
        [sys.executable, "-c", _WORKER, str(REPO)],
        input="".join(json.dumps(c) + "\n" for c in cases),
        capture_output=True,
        text=True,
        env=env,
        cwd=tempfile.gettempdir(),
        check=True,
    )
    return [json.loads(line) for line in out.stdout.splitlines()]


def _witness_lengths(cases: list[dict]) -> list[float]:
    """This checkout's witness per case: worked out once per floor in its frame, turned and checked again."""
    from arcpath.planner.checker import check_path
    from arcpath.planner.geometry import Arc, Line
    from arcpath.planner.geometry import Path as GeoPath
    from tests import manoeuvres as m
    from tests.witness import waypoint_witness

    def turn_path(path, angle):
        c, s = math.cos(angle), math.sin(angle)

        def t(p):
            return (c * p[0] - s * p[1], s * p[0] + c * p[1])

        return GeoPath(
            tuple(
                Line(t(g.start), t(g.end))
                if isinstance(g, Line)
                else Arc(t(g.center), g.radius, g.start_angle + angle, g.sweep)
                for g in path.segments
            )
        )

    cache: dict = {}
    out = []
    for case in cases:
        key = case["build"] if case["kind"] == "issue" else case["seed"]
        if key not in cache:
            if case["kind"] == "issue":
                floor = eval(case["build"], vars(m))
                spec = ISSUE_FLOORS[case["name"]][1]
                if spec is None:
                    path = floor.witness
                else:
                    best = None
                    for arcs in spec:
                        mans = [m.Manoeuvre(m.ring_centres(a, q, 48), o) for a, q, o in arcs]
                        w = m.manoeuvre_witness(floor.scene, floor.route, mans, rounds=3)
                        if w.path is not None and (best is None or w.length < best.length):
                            best = w
                    path = None if best is None else best.path
            else:
                scene = narrow_passage_scene(NarrowPassageParams(case["seed"], 3.0, 10.0, gap=tuple(case["gap"])))
                floor = m.Floor(scene, (scene.point("S"), scene.point("G")))
                path = waypoint_witness(scene, floor.route[0], floor.route[1], count=7, polish=4).path
            cache[key] = (floor, path)
        floor, path = cache[key]
        if path is None:
            out.append(math.inf)
            continue
        f = m.turned(floor, case["angle"])
        w = turn_path(path, case["angle"])
        out.append(w.length if check_path(w, f.scene, f.route).ok else math.inf)
    return out


def _rotations(angles: int, passages: int, before: str) -> None:
    from tour_vs_before import old_site  # bench/ is on the path when run as a script

    print(f"\n## Issue 22 passages at many rotations: {before} against this checkout, one run\n")
    cases = _rotation_cases(angles, passages)
    witness = _witness_lengths(cases)
    with tempfile.TemporaryDirectory() as tmp:
        site = old_site(before, Path(tmp))
        old = _run_cases(site, cases)
    new = _run_cases(None, cases)
    print(
        "| floors | cases | witness found | planned: before / after | worst gap to the witness: before / after "
        "| median gap: before / after | largest spread over rotations: before / after | median time: before / after |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")

    def pct(x: float) -> str:
        return f"{100 * x:+.4f} %" if math.isfinite(x) else "-"

    names = list(dict.fromkeys(c["name"] for c in cases))
    for name in names:
        rows = [k for k, c in enumerate(cases) if c["name"] == name]
        cols = []
        for res in (old, new):
            lengths = [res[k]["length"] for k in rows]
            gaps = [
                lengths[i] / witness[k] - 1
                for i, k in enumerate(rows)
                if math.isfinite(lengths[i]) and math.isfinite(witness[k])
            ]
            planned = sum(math.isfinite(x) for x in lengths)
            finite = [x for x in lengths if math.isfinite(x)]
            spread = (max(finite) / min(finite) - 1) if finite and cases[rows[0]]["kind"] == "issue" else math.nan
            cols.append(
                (
                    planned,
                    max(gaps, default=math.nan),
                    statistics.median(gaps) if gaps else math.nan,
                    spread,
                    statistics.median(res[k]["time"] for k in rows),
                )
            )
        (p0, w0, m0, s0, t0), (p1, w1, m1, s1, t1) = cols
        found = sum(math.isfinite(witness[k]) for k in rows)
        print(
            f"| {name} | {len(rows)} | {found} | {p0} / {p1} | {pct(w0)} / {pct(w1)} | {pct(m0)} / {pct(m1)} "
            f"| {pct(s0)} / {pct(s1)} | {1000 * t0:.0f} / {1000 * t1:.0f} ms |"
        )
    print(
        "\n(A negative gap: the planner is shorter than the witness. The spread is over one floor's rotations;"
        " exact geometry gives 0.)"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--floors", type=int, default=6, help="random floors per clearance/radius setting")
    ap.add_argument("--runs", type=int, default=3, help="timed runs per seed-floor query")
    ap.add_argument("--gain-floors", type=int, default=8, help="random 60-obstacle floors for the refinement gain")
    ap.add_argument(
        "--angles", type=int, default=6, help="rotations per issue-22 floor (22.5 degrees and 0.6 rad first)"
    )
    ap.add_argument("--passages", type=int, default=12, help="random passages (each at a seeded rotation)")
    ap.add_argument("--before", default="main", help="the commit the rotations section compares against")
    ap.add_argument(
        "--sections", default="floors,seed,gain,rotations", help="comma-separated: floors, seed, gain, rotations"
    )
    args = ap.parse_args(argv)
    sections = set(args.sections.split(","))
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
    if "floors" in sections:
        _floor_rows(args.floors)
    if "seed" in sections:
        _seed_times(args.runs)
    if "gain" in sections:
        _refinement_gain(args.gain_floors)
    if "rotations" in sections:
        _rotations(args.angles, args.passages, args.before)
    return 0


if __name__ == "__main__":
    sys.exit(main())
