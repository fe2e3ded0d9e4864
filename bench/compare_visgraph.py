"""arcpath as a point-robot planner against visibility-graph libraries.

With clearance 0 and least turning radius 0 arcpath's tangent graph is the
visibility graph of the obstacles' convex corners, so its shortest paths must
be the exact Euclidean shortest paths that pyvisgraph and extremitypathfinder
compute. The scenes are ``random_scene`` floors (clearance 0, turning radius
0) with the circle obstacles dropped: the peers take polygons only, and a
circle given as a polygon would be a different obstacle. The remaining
polygons are convex and star-shaped (non-convex), simple and disjoint, which
both peers accept (extremitypathfinder: the floor as a counter-clockwise
boundary, obstacles as clockwise holes).

Times are in-process wall times of building the graph from scratch plus the
first query (O -> Z), for every planner alike; interpreter start and imports
are not included. arcpath's is a fresh ``Planner(scene).plan(check=False)``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from peers import PeerEnv, WorkerError, WorkerTimeout, ensure_env, run_worker
from report import Section, fmt_ratio, fmt_s, median

__all__ = ["AGREE_TOL", "PEERS", "Peer", "arcpath_lengths", "point_robot_scene", "run"]

#: Shortest lengths (u) must agree to this.
AGREE_TOL = 1e-6
#: Queries: the first is timed, all are compared.
QUERIES = (("O", "Z"), ("A", "B"), ("O", "C"))


@dataclass(frozen=True, slots=True)
class Peer:
    """A peer library: its display name, venv name, pip requirements, import probe and worker script."""

    label: str
    venv: str
    requirements: tuple[str, ...]
    probe: str
    worker: str


PEERS = (
    # pyvisgraph imports tqdm without declaring it.
    Peer("pyvisgraph", "visgraph", ("pyvisgraph", "tqdm"), "import pyvisgraph", "visgraph_worker.py"),
    # The numba extra is the library's fast path; it pins numpy < 2.
    Peer("extremitypathfinder", "epf", ("extremitypathfinder[numba]",), "import extremitypathfinder", "epf_worker.py"),
)


def point_robot_scene(obstacles: int, seed: int):
    """A ``random_scene`` with clearance 0, turning radius 0 and its circles dropped."""
    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.scene import CircleObstacle

    scene = random_scene(RandomSceneParams(obstacles, seed, clearance=0.0, min_turn_radius=0.0))
    polys = tuple(ob for ob in scene.obstacles if not isinstance(ob, CircleObstacle))
    return dataclasses.replace(scene, name=f"{scene.name}-polygons", obstacles=polys)


def arcpath_lengths(scene, queries: Sequence[tuple[str, str]] = QUERIES, *, planner=None) -> list[float]:
    """arcpath's checked shortest lengths (u) for ``queries`` on one Planner (a new one by default)."""
    from arcpath.planner.plan import Planner

    planner = planner if planner is not None else Planner(scene)
    return [planner.plan([scene.point(a), scene.point(b)], labels=[a, b]).length for a, b in queries]


def _estimate(rows: list[dict], label: str, vertices: int) -> float | None:
    """A peer's time (s) on ``vertices`` vertices, extrapolated from its last two
    scenes by a power law in the vertex count; None without two of them."""
    done = [(r["vertices"], r["peers"][label]["time_s"]) for r in rows if "time_s" in r["peers"].get(label, {})]
    if len(done) < 2 or done[-1][0] <= done[-2][0]:
        return None
    (v1, t1), (v2, t2) = done[-2], done[-1]
    k = math.log(t2 / t1) / math.log(v2 / v1)
    return t2 * (vertices / v2) ** max(k, 1.0)


def _job(scene, repeats: int) -> dict:
    return {
        "bounds": list(scene.bounds),
        "polygons": [[list(v) for v in ob.vertices] for ob in scene.obstacles],
        "queries": [[list(scene.point(a)), list(scene.point(b))] for a, b in QUERIES],
        "repeats": repeats,
    }


def run(
    *,
    sizes: Sequence[int] = (10, 100, 300, 1000),
    seed: int = 1,
    timeout_s: float = 120.0,
    log: Callable[[str], None] = print,
) -> Section:
    """The point-robot section (see the module docstring)."""
    from plan_speed import time_call

    from arcpath.planner.plan import Planner

    t_start = time.perf_counter()
    title = "2. Point robots: against visibility-graph libraries"
    envs: list[PeerEnv] = [ensure_env(p.venv, p.requirements, p.probe, log=log) for p in PEERS]
    too_slow: dict[str, int] = {}
    estimates: list[str] = []
    rows, versions, disagreements = [], {}, []
    for n in sizes:
        scene = point_robot_scene(n, seed)
        repeats = 3 if n <= 100 else 1
        o, z = scene.point("O"), scene.point("Z")
        last: list = []

        def fresh(scene=scene, o=o, z=z, last=last) -> None:
            last[:] = [Planner(scene)]
            last[0].plan([o, z], check=False)

        ours = time_call("arcpath", fresh, repeats)
        lengths = arcpath_lengths(scene, planner=last[0])  # O -> Z again on the last graph, checked
        row = {
            "n": n,
            "polygons": len(scene.obstacles),
            "vertices": sum(len(ob.vertices) for ob in scene.obstacles),
            "floor": scene.bounds[2] - scene.bounds[0],
            "arcpath_s": ours.median_s,
            "lengths": lengths,
            "peers": {},
        }
        log(f"  {n} obstacles ({row['polygons']} polygons): arcpath {fmt_s(ours.median_s)}")
        for peer, env in zip(PEERS, envs):
            cell: dict = {}
            if not env.ok:
                cell["error"] = "not installed"
            elif peer.label in too_slow:
                cell["skipped"] = f"over {timeout_s:g} s at {too_slow[peer.label]} obstacles"
            elif (guess := _estimate(rows, peer.label, row["vertices"])) is not None and guess > 1.5 * timeout_s:
                too_slow[peer.label] = n
                cell["skipped"] = f"not run: est. {guess:.0f} s"
                estimates.append(
                    f"{peer.label} at {n} obstacles: not run, as its times on the two smaller scenes "
                    f"extrapolate (power law in the vertex count) to {guess:.0f} s, over "
                    f"1.5 × the {timeout_s:g} s limit"
                )
            else:
                try:
                    res = run_worker(env, peer.worker, _job(scene, repeats), timeout_s=repeats * timeout_s + 20)
                except WorkerTimeout:
                    too_slow[peer.label] = n
                    cell["skipped"] = f"over {timeout_s:g} s: stopped"
                except WorkerError as err:
                    cell["error"] = str(err)
                else:
                    versions[peer.label] = res["versions"]
                    t = median(res["times_s"])
                    if t > timeout_s:
                        too_slow[peer.label] = n
                    diffs = [abs(a - b) if b is not None else math.inf for a, b in zip(lengths, res["lengths"])]
                    cell.update(time_s=t, ratio=t / ours.median_s, max_diff=max(diffs), lengths=res["lengths"])
                    if max(diffs) > AGREE_TOL:
                        disagreements.append(f"{n} obstacles, {peer.label}: arcpath {lengths} vs {res['lengths']}")
            row["peers"][peer.label] = cell
            log(
                f"    {peer.label}: "
                + (
                    fmt_s(cell["time_s"]) + f", max |dL| {cell['max_diff']:.2e}"
                    if "time_s" in cell
                    else cell.get("skipped", cell.get("error", ""))
                )
            )
        rows.append(row)

    head = "| obstacles (polygons, vertices) | floor (u) | arcpath | "
    head += " | ".join(f"{p.label} | ratio | max \\|ΔL\\|" for p in PEERS) + " |"
    lines = [
        (
            f"Scenes: `random_scene(obstacles=N, seed={seed}, clearance=0, min_turn_radius=0)` with the circles "
            "dropped (the peers take polygons only); the floor grows with N. Queries "
            f"{', '.join(f'{a} → {b}' for a, b in QUERIES)}: the first is timed, all three lengths are compared. "
            "Time: building the graph from scratch plus the first query, median of 3 runs (one at 300 obstacles "
            "and more), in-process, imports excluded. Ratio = peer time / arcpath time (above 1: arcpath is faster). "
            f"max |ΔL|: the largest length difference (u) over the queries; they must agree to {AGREE_TOL:g}. "
            f"A peer that takes over {timeout_s:g} s is stopped and not run on larger scenes."
        ),
        "",
        head,
        "|" + "---|" * (3 + 3 * len(PEERS)),
    ]
    for r in rows:
        cells = [f"{r['n']} ({r['polygons']}, {r['vertices']})", f"{r['floor']:.0f}", fmt_s(r["arcpath_s"])]
        for p in PEERS:
            c = r["peers"][p.label]
            if "time_s" in c:
                flag = "" if c["max_diff"] <= AGREE_TOL else " **DISAGREE**"
                cells += [fmt_s(c["time_s"]), fmt_ratio(c["ratio"]), f"{c['max_diff']:.1e}{flag}"]
            else:
                cells += [c.get("skipped", c.get("error", "")), "—", "—"]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    if versions:
        lines.append(
            "Peer versions: "
            + "; ".join(f"{label}: " + ", ".join(f"{k} {v}" for k, v in vs.items()) for label, vs in versions.items())
            + "."
        )
    for peer, env in zip(PEERS, envs):
        if not env.ok:
            lines.append(f"\n**{peer.label} could not be installed or imported:** `{env.error}`")
    lines += [f"\n{e}." for e in estimates]
    compared = [c["max_diff"] for r in rows for c in r["peers"].values() if "max_diff" in c]
    if disagreements:
        lines += ["", "**LENGTHS DISAGREE — a bug in arcpath or in a peer:**", *[f"- {d}" for d in disagreements]]
    elif compared:
        lines += [
            "",
            (
                f"All compared lengths agree: max |ΔL| = {max(compared):.1e} u over "
                f"{len(compared) * len(QUERIES)} query results."
            ),
        ]
    headline = []
    if disagreements:
        headline.append(
            f"**Point robots: {len(disagreements)} length DISAGREEMENT(s) with the visibility-graph "
            "libraries (section 2)**"
        )
    elif compared:
        parts = []
        for p in PEERS:
            done = [r for r in rows if "ratio" in r["peers"][p.label]]
            skipped = [r for r in rows if "skipped" in r["peers"][p.label]]
            if done:
                last = done[-1]
                parts.append(
                    f"{p.label} {fmt_ratio(last['peers'][p.label]['ratio'])} at {last['n']} obstacles"
                    + (
                        f" (at {skipped[0]['n']}: {skipped[0]['peers'][p.label]['skipped']}, limit {timeout_s:g} s)"
                        if skipped
                        else ""
                    )
                )
        headline.append(
            f"Point robots (clearance 0): shortest lengths agree with pyvisgraph and extremitypathfinder "
            f"to {max(compared):.1e} u; peer time / arcpath time (graph build + query): " + ", ".join(parts)
        )
    return Section(
        title,
        "\n".join(lines) + "\n",
        tuple(headline),
        {"rows": rows, "versions": versions, "disagreements": disagreements},
        time.perf_counter() - t_start,
    )
