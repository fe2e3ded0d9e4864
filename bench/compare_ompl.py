"""arcpath's exact shortest paths against OMPL's asymptotically optimal samplers.

On the seed scene, for O -> A and O -> B: arcpath plans the exact shortest
line–arc path (free start and goal headings). OMPL (BIT* and RRT*, Dubins
state space of radius 10, path-length objective) is then given the same
start and goal *and arcpath's headings there* (``Path.heading_at`` at s = 0
and s = L), so it solves the same fixed-heading problem, for which arcpath's
path is also optimal. Each (planner, time budget) runs with several seeds,
one process per run (``ompl.util.RNG.setSeed`` before anything samples).

OMPL runs in ``bench/.venv-ompl``; see ``bench/workers/ompl_worker.py`` for
its validity checker (exact shapely distances, a plain Python callable).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from peers import WorkerError, ensure_env, run_worker
from report import Section, fmt_len, fmt_s, median

__all__ = ["OMPL_REQUIREMENTS", "run"]

OMPL_REQUIREMENTS = ("ompl", "numpy", "shapely")
PLANNERS = ("BITstar", "RRTstar")
#: Motion checking resolution, a fraction of the state space's extent.
RESOLUTION = 0.002


def _clearance(x: float | None, scene) -> str:
    """The least clearance (u), starred when under the scene's."""
    if x is None:
        return "—"
    return f"{x:.2f}" + ("*" if x < scene.clearance - 1e-6 else "")


def _seeds(n: int) -> str:
    return "seed 1" if n == 1 else f"seeds 1–{n}"


def _job(scene, result, planner: str, budget: float, seed: int) -> dict:
    from arcpath.planner.scene import CircleObstacle

    path = result.path
    return {
        "bounds": list(scene.bounds),
        "clearance": scene.clearance,
        "turn_radius": max(scene.min_turn_radius, 1e-9),
        "polygons": [[list(v) for v in ob.vertices] for ob in scene.obstacles if not isinstance(ob, CircleObstacle)],
        "circles": [[*ob.center, ob.radius] for ob in scene.obstacles if isinstance(ob, CircleObstacle)],
        "start": [*path.start, path.heading_at(0.0)],
        "goal": [*path.end, path.heading_at(path.length)],
        "planner": planner,
        "budget_s": budget,
        "seed": seed,
        "resolution": RESOLUTION,
    }


def run(
    *,
    budgets: Sequence[float] = (1.0, 5.0),
    seeds: int = 5,
    goals: Sequence[str] = ("A", "B"),
    log: Callable[[str], None] = print,
) -> Section:
    """The OMPL section (see the module docstring)."""
    from plan_speed import time_call

    from arcpath.commands.common import DEFAULT_SCENE
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene

    t_start = time.perf_counter()
    title = "1. Against OMPL (sampling-based, Dubins car)"
    env = ensure_env("ompl", OMPL_REQUIREMENTS, "from ompl import base, geometric, util", log=log)
    if not env.ok:
        body = (
            "**OMPL could not be installed or imported on this machine, so there are no OMPL numbers.**\n\n"
            f"Error: `{env.error}`\n"
        )
        return Section(
            title,
            body,
            ("OMPL: not available on this machine (see section 1)",),
            {"error": env.error},
            time.perf_counter() - t_start,
        )

    scene = load_scene(DEFAULT_SCENE)
    rows, versions, notes = [], {}, []
    for goal in goals:
        pts = [scene.point("O"), scene.point(goal)]
        result = Planner(scene).plan(pts, labels=["O", goal])  # checked once
        cold = time_call("cold", lambda pts=pts: Planner(scene).plan(pts, check=False), 7)
        L = result.length
        for planner in PLANNERS:
            for budget in budgets:
                runs = []
                for seed in range(1, seeds + 1):
                    try:
                        runs.append(
                            run_worker(
                                env,
                                "ompl_worker.py",
                                _job(scene, result, planner, budget, seed),
                                timeout_s=budget + 120,
                            )
                        )
                    except WorkerError as err:
                        notes.append(f"O → {goal}, {planner}, {budget:g} s, seed {seed}: {err}")
                versions = runs[-1]["versions"] if runs else versions
                exact = [r for r in runs if r["exact"]]
                lengths = [r["length"] for r in exact]
                gaps = [100.0 * (x - L) / L for x in lengths]
                rows.append(
                    {
                        "query": f"O → {goal}",
                        "planner": planner,
                        "budget_s": budget,
                        "runs": len(runs),
                        "exact": len(exact),
                        "approx": sum(1 for r in runs if r["solved"] and not r["exact"]),
                        "median_length": median(lengths) if lengths else None,
                        "best_length": min(lengths) if lengths else None,
                        "median_gap": median(gaps) if gaps else None,
                        "best_gap": min(gaps) if gaps else None,
                        "min_clearance": min((r["min_clearance"] for r in exact), default=None),
                        "checks_per_s": median([r["valid_checks"] / r["solve_s"] for r in runs]) if runs else None,
                        "spacing": runs[0]["check_spacing_u"] if runs else None,
                        "arcpath_length": L,
                        "arcpath_s": cold.median_s,
                        "heading0": result.path.heading_at(0.0),
                        "heading1": result.path.heading_at(L),
                    }
                )
                r = rows[-1]
                log(
                    f"  O->{goal} {planner} {budget:g}s: exact {r['exact']}/{r['runs']}, "
                    f"median gap {r['median_gap'] if r['median_gap'] is None else round(r['median_gap'], 2)} %"
                )

    lines = [
        (
            f"Scene `{scene.name}` (seed scene), clearance {scene.clearance:g}, turning radius "
            f"{scene.min_turn_radius:g}. OMPL {versions.get('ompl', '?')}: `ompl.base.DubinsStateSpace"
            f"({scene.min_turn_radius:g})`, `PathLengthOptimizationObjective`, `ompl.geometric.BITstar` / `RRTstar`, "
            f"time budgets {', '.join(f'{b:g} s' for b in budgets)}, {_seeds(seeds)} (`ompl.util.RNG.setSeed`, "
            "one process per run)."
        ),
        "",
        (
            "**OMPL is given the start and goal headings of arcpath's optimal path** (`Path.heading_at(0)` and "
            "`Path.heading_at(L)`), so both solve the same fixed-heading problem; arcpath solves the harder "
            "free-heading one, and its path is optimal for both. Gap = OMPL length / arcpath length − 1 over the "
            "runs that reached the goal exactly (approximate solutions stop short of it and get no gap). "
            "arcpath's time is a fresh `Planner(scene).plan()` (tangent-graph build + query, checker off), "
            "median of 7, in this process."
        ),
        "",
        (
            "| query | headings (rad) | planner | budget | exact / runs | OMPL length: median (best) | gap: median (best) "
            "| least clearance | OMPL checks/s | arcpath length | arcpath time |"
        ),
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        approx = f" (+{r['approx']} approx.)" if r["approx"] else ""
        gap = "—" if r["median_gap"] is None else f"{r['median_gap']:+.2f} % ({r['best_gap']:+.2f} %)"
        length = "—" if r["median_length"] is None else f"{r['median_length']:.2f} ({r['best_length']:.2f})"
        lines.append(
            f"| {r['query']} | {r['heading0']:.4f} → {r['heading1']:.4f} | {r['planner']} | {r['budget_s']:g} s "
            f"| {r['exact']} / {r['runs']}{approx} | {length} | {gap} | {_clearance(r['min_clearance'], scene)} "
            f"| {r['checks_per_s']:.0f} | {r['arcpath_length']:.4f} | {fmt_s(r['arcpath_s'])} |"
        )
    spacing = next((r["spacing"] for r in rows if r["spacing"]), None)
    lines += [
        "",
        (
            "Least clearance: the smallest obstacle distance (u) along any exact OMPL path, sampled every ~0.1 u; "
            f"OMPL checks motions at discrete states {fmt_len(spacing, 2)} u apart (resolution {RESOLUTION:g} of the "
            "space's extent), so it can cut a corner between two checked states: a value under the clearance (starred) "
            "is by how much. OMPL checks/s: "
            "state validity checks per second of `solve`; each is a call into the Python checker, which bounds "
            "how much OMPL samples in its budget."
        ),
    ]
    if notes:
        lines += ["", "Runs that failed:", *[f"- {n}" for n in notes]]
    headline = []
    top = max(budgets)
    parts, ours = [], []
    for goal in goals:
        query = [r for r in rows if r["query"] == f"O → {goal}"]
        ours.append(f"{fmt_s(query[0]['arcpath_s'])} for O → {goal}" if query else "")
        at_top = [r for r in query if r["budget_s"] == top and r["best_gap"] is not None]
        if at_top:
            best = min(at_top, key=lambda r: r["best_gap"])
            parts.append(f"{best['best_gap']:+.2f} % on O → {goal} ({best['planner']})")
        else:
            parts.append(f"(no exact solution) on O → {goal}")
    headline.append(
        f"Exact vs sampling (seed scene, OMPL given arcpath's optimal headings): OMPL's best path in "
        f"{top:g} s, over {seeds} seed{'s' if seeds > 1 else ''} each of BIT* and RRT*, is longer than arcpath's exact one by "
        + " and ".join(parts)
        + "; arcpath takes "
        + ", ".join(o for o in ours if o)
    )
    return Section(
        title,
        "\n".join(lines) + "\n",
        tuple(headline),
        {"rows": rows, "versions": versions},
        time.perf_counter() - t_start,
    )
