"""The ant colony planner against the exact planner, on the same graphs.

For every query the exact planner's path is the reference. Each ACO run
(``Planner.plan(..., method="aco")``) is scored by

* whether it found the optimum (length within ``LENGTH_MATCH_TOL`` of the exact one),
* its gap ``(L_aco - L_exact) / L_exact`` in percent,
* its planning time against the exact planner's (both on an already built
  graph, checker excluded; every ACO path is then checked separately and the
  count of checker failures is reported, which must be 0).

Queries: the seed scene's legs O→A, O→B, O→C and the tour O→A→B→C→O (``--seeds``
colony seeds each), and random factory floors from :mod:`planner.generate`
crossed corner to corner, O→Z (``--scenes`` floors × ``--scene-seeds`` colony
seeds, plus a few larger floors whose graphs are built lazily). A second table
varies one parameter at a time on the random floors.

Writes the tables to ``docs/aco_vs_exact.md`` and prints them. Times are
wall-clock on a shared machine; there are no pass/fail assertions.

Run: ``.venv/bin/python bench/aco_vs_exact.py [--seeds 20] [--scenes 20] [--scene-seeds 3]``
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arcpath.planner.aco import AcoParams
from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.plan import Planner
from arcpath.planner.scene_io import load_scene
from arcpath.planner.tolerances import LENGTH_MATCH_TOL

__all__ = ["Query", "Score", "main", "run_config"]

SEED_SCENE = REPO / "scenes" / "cumcm2012.toml"
OUT = REPO / "docs" / "aco_vs_exact.md"
#: The paper's own ant colony result on O→B (u).
PAPER_OB = 854.3759
#: Speed target for the default colony on the seed O→B (s).
OB_TARGET_S = 2.0


@dataclass
class Query:
    """One route on one scene, with the exact planner's answer."""

    label: str
    planner: Planner
    points: list
    exact_length: float = 0.0
    exact_time_s: float = 0.0


@dataclass
class Score:
    """ACO runs on a group of queries."""

    runs: int = 0
    hits: int = 0
    gaps: list = field(default_factory=list)
    aco_s: list = field(default_factory=list)
    exact_s: list = field(default_factory=list)
    failures: int = 0  # no tour found
    bad_paths: int = 0  # checker failures (must stay 0)

    def row(self, name: str, params: str) -> str:
        if not self.gaps:
            return f"| {name} | {params} | {self.runs} | – | – | – | – | – | – | {self.failures} |"
        med_a, med_e = statistics.median(self.aco_s), statistics.median(self.exact_s)
        return (
            f"| {name} | {params} | {self.runs} | {100 * self.hits / self.runs:.0f} % | "
            f"{statistics.fmean(self.gaps):.3f} | {max(self.gaps):.3f} | {med_a:.3f} | {med_e * 1000:.1f} | "
            f"{med_a / med_e:.0f}× | {self.failures}{'' if not self.bad_paths else f', {self.bad_paths} BAD PATHS'} |"
        )


HEADER = (
    "| queries | colony | runs | optimum found | mean gap % | worst gap % | ACO median s | exact median ms | "
    "slower by | no tour |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
)


def _timed(fn, repeats: int = 1):
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def prepare(q: Query) -> Query | None:
    """Solve ``q`` exactly (warm graph, best of 3); None if it has no path."""
    try:
        q.planner.plan(q.points, check=False)
    except NoPathError:
        return None
    res, q.exact_time_s = _timed(lambda: q.planner.plan(q.points, check=False), 3)
    q.exact_length = res.length
    return q


def run_config(queries: list[Query], params_of, colony_seeds: list[int]) -> Score:
    """Run the colony ``params_of(seed)`` on every query for every seed."""
    sc = Score()
    for q in queries:
        for s in colony_seeds:
            sc.runs += 1
            try:
                res, dt = _timed(
                    lambda q=q, s=s: q.planner.plan(q.points, method="aco", aco_params=params_of(s), check=False)
                )
            except NoPathError:
                sc.failures += 1
                continue
            if not check_path(res.path, q.planner.scene, res.points).ok:
                sc.bad_paths += 1
            gap = (res.length - q.exact_length) / q.exact_length * 100.0
            sc.gaps.append(gap)
            sc.hits += res.length - q.exact_length <= LENGTH_MATCH_TOL
            sc.aco_s.append(dt)
            sc.exact_s.append(q.exact_time_s)
    return sc


def _describe(p: AcoParams) -> str:
    extra = []
    if p.alpha != 1.0:
        extra.append(f"α={p.alpha:g}")
    return f"{p.heuristic}, β={p.beta:g}, {p.ants}×{p.generations}" + (", " + ", ".join(extra) if extra else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="colony seeds per seed-scene query")
    ap.add_argument("--scenes", type=int, default=20, help="random 30-obstacle floors")
    ap.add_argument("--scene-seeds", type=int, default=3, help="colony seeds per random floor")
    ap.add_argument("--large-scenes", type=int, default=4, help="random 100-obstacle floors (lazy graphs)")
    ap.add_argument("--out", default=str(OUT), help="markdown file to write")
    args = ap.parse_args(argv)

    seed_scene = load_scene(SEED_SCENE)
    sp = Planner(seed_scene)
    legs = {
        name: prepare(Query(name, sp, [seed_scene.point(c) for c in name.replace("→", "")]))
        for name in ("O→A", "O→B", "O→C", "O→A→B→C→O")
    }
    floors = []
    k = 0
    while len(floors) < args.scenes and k < 10 * args.scenes + 10:
        scene = random_scene(RandomSceneParams(obstacles=30, seed=k))
        q = prepare(Query(f"floor {k}", Planner(scene), [scene.point("O"), scene.point("Z")]))
        if q is not None:
            floors.append(q)
        k += 1
    large = []
    for k in range(args.large_scenes):
        scene = random_scene(RandomSceneParams(obstacles=100, seed=1000 + k))
        q = prepare(Query(f"large {k}", Planner(scene), [scene.point("O"), scene.point("Z")]))
        if q is not None:
            large.append(q)
    seeds = list(range(1, args.seeds + 1))
    floor_seeds = list(range(1, args.scene_seeds + 1))

    lines = [
        "# The ant colony planner against the exact planner",
        "",
        "Written by `bench/aco_vs_exact.py`. The exact planner's path is the reference for every query;",
        'each ACO run (`Planner.plan(..., method="aco")`, a MAX–MIN Ant System on the same tangent graph,',
        f"see `planner/aco.py`) is scored by whether it found the optimum (within {LENGTH_MATCH_TOL:g} u), its gap in percent,",
        "and its planning time (graph already built, checker excluded, best of 1 run; the exact time is the",
        "best of 3). Every ACO path was then run through the independent checker: a failure would show as",
        "BAD PATHS in the last column. Objective: length. Evaporation ρ = 0.8 (the fraction of pheromone that",
        "evaporates per generation, as in the paper's code), α = 1, p_best = 0.05 unless stated.",
        "",
        (
            f"Machine: {platform.machine()}, Python {platform.python_version()}, "
            f"load average {os.getloadavg()[0]:.1f} (shared; times are indicative)."
        ),
        "",
        "## Default colony (the paper's 50 ants × 100 generations)",
        "",
        HEADER,
    ]
    default_ob: Score | None = None
    for heuristic in ("step", "goal"):
        for name, q in legs.items():
            if q is None:
                continue
            sc = run_config([q], lambda s, h=heuristic: AcoParams(seed=s, heuristic=h), seeds)
            if name == "O→B" and heuristic == "step":
                default_ob = sc
            lines.append(sc.row(f"seed {name} ({args.seeds} seeds)", _describe(AcoParams(heuristic=heuristic))))
            print(lines[-1], flush=True)
        sc = run_config(floors, lambda s, h=heuristic: AcoParams(seed=s, heuristic=h), floor_seeds)
        lines.append(
            sc.row(
                f"{len(floors)} random 30-obstacle floors, O→Z × {len(floor_seeds)} seeds",
                _describe(AcoParams(heuristic=heuristic)),
            )
        )
        print(lines[-1], flush=True)
        if large:
            sc = run_config(large, lambda s, h=heuristic: AcoParams(seed=s, heuristic=h), floor_seeds[:2])
            lines.append(
                sc.row(
                    f"{len(large)} random 100-obstacle floors (lazy graph), O→Z × {min(2, len(floor_seeds))} seeds",
                    _describe(AcoParams(heuristic=heuristic)),
                )
            )
            print(lines[-1], flush=True)
    lines += [
        "",
        "`step`: η = 1/(arc + tangent), the textbook heuristic and the default; `goal`: η = 1/(arc + tangent +",
        "straight line to the goal). The gap is never negative on two-point routes: the ants walk the exact",
        "planner's graph, so the exact optimum bounds them.",
        "",
    ]
    if default_ob is not None and default_ob.aco_s:
        lines.append(
            f"Seed O→B with default parameters: median {statistics.median(default_ob.aco_s):.2f} s, worst "
            f"{max(default_ob.aco_s):.2f} s per run (target < {OB_TARGET_S:g} s); optimum "
            f"{legs['O→B'].exact_length:.4f} u found in {default_ob.hits} of {default_ob.runs} runs "
            f"(the paper's ant colony: {PAPER_OB} u)."
        )
        lines.append("")

    lines += [
        f"## One parameter at a time ({len(floors)} random 30-obstacle floors, O→Z × {len(floor_seeds)} seeds)",
        "",
        HEADER,
    ]
    variants = [
        AcoParams(),
        AcoParams(beta=2.0),
        AcoParams(beta=5.0),
        AcoParams(alpha=0.0),
        AcoParams(ants=10, generations=20),
        AcoParams(ants=200, generations=100),
        AcoParams(heuristic="goal"),
        AcoParams(heuristic="goal", alpha=0.0),
        AcoParams(heuristic="goal", ants=10, generations=20),
    ]
    for v in variants:

        def params_of(s, v=v):
            return AcoParams(
                ants=v.ants, generations=v.generations, alpha=v.alpha, beta=v.beta, heuristic=v.heuristic, seed=s
            )

        sc = run_config(floors, params_of, floor_seeds)
        lines.append(sc.row("random floors", _describe(v)))
        print(lines[-1], flush=True)
    lines += [
        "",
        "α = 0 switches the pheromone off: the same number of ants sampling with the heuristic alone.",
        "",
    ]
    text = "\n".join(lines)
    Path(args.out).write_text(text)
    print()
    print(text)
    print(f"\nwritten to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
