"""How arcpath's planning time and memory grow with the number of obstacles.

For each N a fresh process (``python bench/scaling.py --worker N``) makes
``random_scene(N)`` (default floor, growing with N), then, several times over,
builds a ``Planner``'s tangent graph, answers the cross-map query O -> Z and
answers it again on the cached graph (on a lazy graph the second query reuses
the tangents the first one worked out), then plans the tours O -> C -> Z and
O -> A -> B -> C -> Z on fresh planners (the tour curves next to the direct one). Memory: the process's peak resident
set (``VmHWM``) before and after planning, and the
``tracemalloc`` peak of one more build + query (Python and NumPy allocations;
GEOS's own are not traced).

It also times whole processes, ``arcpath plan --scene FILE --route O Z
--json``, on the issue's two reference floors (100 obstacles on 800 x 800,
1000 on 4000 x 4000), next to the bare interpreter start, and draws a log–log
plot.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
for _p in (str(BENCH), str(REPO)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

from report import Section, fmt_s, median

__all__ = ["PROCESS_GOALS", "measure", "plot", "run"]

#: (obstacles, floor side u, whole-process goal s) from the issue.
PROCESS_GOALS = ((100, 800.0, 1.0), (1000, 4000.0, 10.0))


def measure(n: int, seed: int, repeats: int, size: float | None = None) -> dict:
    """Time and memory of planning O -> Z on ``random_scene(n, seed, size)`` in this process."""
    import tracemalloc

    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene import CircleObstacle

    scene = random_scene(RandomSceneParams(n, seed, size))
    pts = [scene.point("O"), scene.point("Z")]
    rss0 = _peak_rss_mb()
    build, first, second = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        planner = Planner(scene)
        graph = planner.graph
        t1 = time.perf_counter()
        planner.plan(pts, check=False)
        t2 = time.perf_counter()
        result = planner.plan(pts, check=False)
        t3 = time.perf_counter()
        build.append(t1 - t0)
        first.append(t2 - t1)
        second.append(t3 - t2)
    tours = {}
    for key, names in (("tour1_s", "OCZ"), ("tour3_s", "OABCZ")):
        tours[key] = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            Planner(scene).plan([scene.point(p) for p in names], check=False)
            tours[key].append(time.perf_counter() - t0)
    rss1 = _peak_rss_mb()
    tracemalloc.start()
    Planner(scene).plan(pts, check=False)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    planner.plan(pts)  # the independent checker passes the path
    return {
        "n": n,
        "floor": scene.bounds[2] - scene.bounds[0],
        "polygons": sum(1 for ob in scene.obstacles if not isinstance(ob, CircleObstacle)),
        "circles": len(graph.circles),
        "lazy": graph.lazy,
        "length": result.length,
        "build_s": build,
        "first_s": first,
        "second_s": second,
        "total_s": [a + b for a, b in zip(build, first)],
        **tours,
        "rss_before_mb": rss0,
        "rss_after_mb": rss1,
        "tracemalloc_peak_mb": peak / 2**20,
    }


def _peak_rss_mb() -> float:
    """This process's peak resident set (MB).

    Linux's ``VmHWM`` belongs to the process image since its ``exec``; the
    ``getrusage`` maximum would also count the parent's memory at ``fork``.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except (OSError, ValueError):
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _worker(n: int, seed: int, repeats: int, timeout_s: float) -> dict:
    import subprocess

    res = subprocess.run(
        [sys.executable, str(Path(__file__)), "--worker", str(n), "--seed", str(seed), "--repeats", str(repeats)],
        check=False,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        cwd=REPO,
    )
    if res.returncode != 0:
        raise RuntimeError(f"scaling worker N={n} failed: {res.stderr.strip().splitlines()[-1:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def _runs(n: int) -> str:
    return "one run" if n == 1 else f"medians of {n} runs"


def _slope(ns: Sequence[float], ts: Sequence[float]) -> float:
    """Least-squares slope of log t against log N."""
    import numpy as np

    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def plot(rows: list[dict], processes: list[dict], out: Path) -> None:
    """The log–log plot of time and memory against N, to ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns = [r["n"] for r in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4))
    for key, label, style in (
        ("total_s", "graph build + first query", "o-"),
        ("build_s", "graph build", "s--"),
        ("first_s", "first query", "^--"),
        ("second_s", "second query (cached graph)", "v:"),
        ("tour1_s", "tour O → C → Z, build + query", "D-"),
        ("tour3_s", "tour O → A → B → C → Z, build + query", "P-"),
    ):
        if all(key in r for r in rows):
            ax.loglog(ns, [median(r[key]) for r in rows], style, label=label)
    for p in processes:
        if p.get("median_s") is not None:
            ax.loglog([p["n"]], [p["median_s"]], "k*", ms=11)
            ax.annotate(
                f"whole process,\n{p['floor']:.0f}² floor",
                (p["n"], p["median_s"]),
                fontsize=8,
                xytext=(-8, -4),
                textcoords="offset points",
                ha="right",
                va="top",
            )
            ax.loglog([p["n"]], [p["goal_s"]], "r_", ms=16, mew=2)
    ax.plot([], [], "r_", ms=12, mew=2, label="goal of the whole-process direct query (★)")
    ax.set_xlabel("obstacles N")
    ax.set_ylabel("wall time (s)")
    ax.set_title("arcpath plan: direct query and tours")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    bx.loglog(ns, [r["tracemalloc_peak_mb"] for r in rows], "o-", label="tracemalloc peak (build + query)")
    bx.loglog(
        ns,
        [max(r["rss_after_mb"] - r["rss_before_mb"], 1e-3) for r in rows],
        "s--",
        label="peak RSS growth while planning",
    )
    bx.loglog(ns, [r["rss_after_mb"] for r in rows], "^:", label="peak RSS of the process")
    bx.set_xlabel("obstacles N")
    bx.set_ylabel("memory (MB)")
    bx.set_title("memory")
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _processes(runs: int, log: Callable[[str], None]) -> list[dict]:
    from plan_speed import time_processes

    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.scene_io import scene_to_toml

    arcpath = Path(sys.executable).with_name("arcpath")
    cmd = [str(arcpath)] if arcpath.exists() else [sys.executable, "-m", "arcpath"]
    out = []
    with tempfile.TemporaryDirectory(prefix="arcpath-bench-") as tmp:
        commands = [("baseline", [sys.executable, "-c", "pass"])]
        for n, size, goal in PROCESS_GOALS:
            path = Path(tmp) / f"random-{n}-{size:.0f}.toml"
            path.write_text(scene_to_toml(random_scene(RandomSceneParams(n, 0, size))), encoding="utf-8")
            commands.append((f"{n}", [*cmd, "plan", "--scene", str(path), "--route", "O", "Z", "--json"]))
            out.append({"n": n, "floor": size, "goal_s": goal})
        log(
            f"  whole processes: {runs} rounds (+1 warm-up) of python -c pass and arcpath plan on "
            + ", ".join(f"{n} obstacles/{size:.0f}²" for n, size, _ in PROCESS_GOALS)
        )
        try:
            timings = time_processes(commands, runs)
        except SystemExit as err:  # a failed process
            for p in out:
                p["error"] = str(err)
            return out
    base = timings[0].median_s
    for p, t in zip(out, timings[1:]):
        p.update(median_s=t.median_s, min_s=t.min_s, max_s=t.max_s, runs=len(t.times_s), baseline_s=base)
    return out


def run(
    *,
    sizes: Sequence[int] = (10, 30, 100, 300, 1000),
    seed: int = 0,
    repeats: int = 3,
    process_runs: int = 3,
    plot_path: Path | None = None,
    plot_link: str | None = None,
    log: Callable[[str], None] = print,
) -> Section:
    """The scaling section (see the module docstring)."""
    from arcpath.planner.graph import LAZY_CIRCLES

    t_start = time.perf_counter()
    title = "4. Scaling with the number of obstacles"
    rows = []
    for n in sizes:
        rows.append(_worker(n, seed, repeats, timeout_s=600))
        r = rows[-1]
        log(
            f"  N={n}: build+query {fmt_s(median(r['total_s']))}, second query {fmt_s(median(r['second_s']))}, "
            f"tracemalloc peak {r['tracemalloc_peak_mb']:.1f} MB"
        )
    processes = _processes(process_runs, log)
    big = [r for r in rows if r["n"] >= 100]
    slope = _slope([r["n"] for r in big], [median(r["total_s"]) for r in big]) if len(big) >= 2 else math.nan
    lines = [
        (
            f"`random_scene(N, seed={seed})` on its default floor (side max(200, 80·√N) u: the seed scene's obstacle "
            "density), clearance 10, turning radius 10, query O → Z (near opposite corners). Each N runs in a fresh "
            f"process; times are {_runs(repeats)}, checker off (the CLI below runs it). Graphs above "
            f"{LAZY_CIRCLES} circles are lazy: their tangents are worked out as the search reaches them, so the first query "
            "pays for them and the second reuses them. The tours O → C → Z and O → A → B → C → Z run on a fresh "
            "`Planner` (graph built in the call)."
        ),
        "",
        (
            "| N | floor (u) | circles | graph build | first query | build + first query | second query "
            "| tour O→C→Z | tour O→A→B→C→Z | tracemalloc peak | peak RSS (before → after planning) "
            "| length O → Z (u) |"
        ),
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['floor']:.0f} | {r['circles']}{' (lazy)' if r['lazy'] else ''} "
            f"| {fmt_s(median(r['build_s']))} | {fmt_s(median(r['first_s']))} | {fmt_s(median(r['total_s']))} "
            f"| {fmt_s(median(r['second_s']))} | {fmt_s(median(r['tour1_s']))} | {fmt_s(median(r['tour3_s']))} "
            f"| {r['tracemalloc_peak_mb']:.1f} MB "
            f"| {r['rss_before_mb']:.0f} → {r['rss_after_mb']:.0f} MB | {r['length']:.4f} |"
        )
    lines += [
        "",
    ]
    if math.isfinite(slope):
        lines += [
            (
                f"Build + first query grows about as N^{slope:.2f} (least-squares slope of log time on log N over "
                f"N ≥ 100, where every graph is lazy; smaller ones, of up to {LAZY_CIRCLES} circles, are built "
                "all-pairs)."
            ),
            "",
        ]
    lines += [
        (
            "Whole process `arcpath plan --scene FILE --route O Z --json` (interpreter start, imports, scene "
            "parsing, planning, the independent check and the JSON), "
            f"{_runs(process_runs)} after a warm-up, next to `python -c pass`:"
        ),
        "",
        "| scene | median | min | max | `python -c pass` | goal | met |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    headline = []
    for p in processes:
        label = f"{p['n']} obstacles, {p['floor']:.0f} × {p['floor']:.0f}"
        if "error" in p:
            lines.append(f"| {label} | failed: {p['error']} | | | | < {p['goal_s']:g} s | **no** |")
            headline.append(f"Scaling: `arcpath plan` on {label} FAILED ({p['error']})")
            continue
        met = p["median_s"] < p["goal_s"]
        lines.append(
            f"| {label} | {fmt_s(p['median_s'])} | {fmt_s(p['min_s'])} | {fmt_s(p['max_s'])} "
            f"| {fmt_s(p['baseline_s'])} | < {p['goal_s']:g} s | {'yes' if met else '**no**'} |"
        )
        headline.append(
            f"Scaling: whole `arcpath plan` process on {label}: {fmt_s(p['median_s'])} "
            f"(goal < {p['goal_s']:g} s: {'met' if met else '**not met**'})"
        )
    last = rows[-1]
    headline.append(
        f"Scaling: graph build + O → Z query on {last['n']} obstacles ({last['floor']:.0f}² floor): "
        f"{fmt_s(median(last['total_s']))}, a second query {fmt_s(median(last['second_s']))}"
        + (f"; time grows about as N^{slope:.2f}" if math.isfinite(slope) else "")
    )
    if plot_path is not None:
        plot(rows, processes, plot_path)
        lines += ["", f"![arcpath scaling, log–log]({plot_link or plot_path.name})"]
    return Section(
        title,
        "\n".join(lines) + "\n",
        tuple(headline),
        {"rows": rows, "processes": processes, "slope": slope},
        time.perf_counter() - t_start,
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="arcpath scaling benchmark (normally run by bench/run.py)")
    ap.add_argument("--worker", type=int, metavar="N", help="measure N obstacles in this process, print JSON")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    if args.worker is not None:
        print(json.dumps(measure(args.worker, args.seed, args.repeats)))
        return 0
    section = run(seed=args.seed, repeats=args.repeats, plot_path=REPO / "docs" / "scaling.png")
    print(section.body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
