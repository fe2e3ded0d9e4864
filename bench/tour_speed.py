"""How fast tours and the time objective are on large floors (the tours-at-scale issue).

Two parts, in one run so the figures compare:

* **Where a tour's time goes** (in this process, one planner call per query on
  a fresh ``Planner``): graph build, ring candidates (the waypoints' turning
  circles and their free arcs), forward leg searches (with the point-to-point
  searches that bound a tour's rest), the backward pricing search, refinement (the projected L-BFGS and its exact clearance check) and validation
  (the independent checker), found by timing those functions (exclusive
  time: a call inside another is counted once, in the inner one).
* **Whole processes**, ``arcpath plan --scene FILE --route ... --json``, next
  to the bare interpreter start ``python -c pass`` measured in the same
  rounds: median wall time and peak resident set (``ru_maxrss`` of each
  child, from ``os.wait4``). Scenes come from ``arcpath scene random
  --obstacles N --size S --seed K`` as a user would make them.

Run: ``.venv/bin/python bench/tour_speed.py [--runs 3] [--big] [--out docs/tour_speed.md]`` (``--big``
adds the 10,000-obstacle queries on 12,000 x 12,000, each run once: the
direct query, tours and the time objective; they take a few minutes). Prints markdown; there are no pass/fail assertions.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from report import PhaseTimer

__all__ = ["GOALS", "breakdown", "main", "time_process"]

REPO = Path(__file__).resolve().parents[1]

#: (label, obstacles, floor side u, seed, route, objective, goal s) — the issue's table.
GOALS = (
    ("1000 obstacles, direct", 1000, 4000.0, 1, "O Z", "length", 1.5),
    ("1000 obstacles, one waypoint", 1000, 4000.0, 1, "O C Z", "length", 5.0),
    ("1000 obstacles, three-waypoint tour", 1000, 4000.0, 1, "O A B C Z", "length", 12.0),
    ("1000 obstacles, three-waypoint tour (seed 2)", 1000, 4000.0, 2, "O A B C Z", "length", 12.0),
    ("seed tour, --objective time", 0, 0.0, 0, "O A B C O", "time", 1.0),
)
#: With ``--big``, each run once: the issue's 10,000-obstacle direct query,
#: and, with no goal (None), what the CLI's large-scene warning quotes:
#: tours and the time objective on the same floor.
BIG = (
    ("10,000 obstacles on 12,000 × 12,000, direct", 10000, 12000.0, 1, "O Z", "length", 20.0),
    ("10,000 obstacles, one waypoint", 10000, 12000.0, 1, "O C Z", "length", None),
    ("10,000 obstacles, three-waypoint tour", 10000, 12000.0, 1, "O A B C Z", "length", None),
    ("10,000 obstacles, direct, --objective time", 10000, 12000.0, 1, "O Z", "time", None),
)
BIG_LABELS = frozenset(q[0] for q in BIG)

#: What :func:`breakdown` reports, in order.
PHASES = ("graph build", "ring candidates", "leg searches", "backward pricing", "refinement", "validation")


def _arcpath() -> list[str]:
    script = Path(sys.executable).with_name("arcpath")
    return [str(script)] if script.exists() else [sys.executable, "-m", "arcpath"]


def _scene_file(tmp: Path, n: int, size: float, seed: int) -> str:
    """The scene a user gets from ``arcpath scene random``; n = 0: the bundled seed scene."""
    if n == 0:
        from arcpath.scenes import SEED_SCENE_NAME

        return SEED_SCENE_NAME
    path = tmp / f"random-{n}-{size:.0f}-{seed}.toml"
    if not path.exists():
        out = subprocess.run(
            [*_arcpath(), "scene", "random", "--obstacles", str(n), "--size", f"{size:g}", "--seed", str(seed)],
            check=True,
            capture_output=True,
            text=True,
        )
        path.write_text(out.stdout, encoding="utf-8")
    return str(path)


def time_process(argv: Sequence[str]) -> tuple[float, float]:
    """Wall time (s) and peak resident set (MB) of one run of ``argv``; fails loudly if it does."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(list(argv), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=REPO)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}): {err.strip()[-300:]}")
    return wall, usage.ru_maxrss / 1024


def breakdown(scene_ref: str, route: str, objective: str) -> dict:
    """One planning call on a fresh ``Planner``, its time split into :data:`PHASES`."""
    from arcpath.planner import plan as plan_mod
    from arcpath.planner import route as route_mod
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene
    from arcpath.scenes import bundled_scene_path

    scene = load_scene(scene_ref if scene_ref.endswith(".toml") else bundled_scene_path(scene_ref))
    points = [scene.point(p) for p in route.split()]
    ph = PhaseTimer(PHASES)
    saved = {
        name: getattr(route_mod, name)
        for name in (
            "build_graph",
            "ring_layers",
            "free_arcs",
            "_leg",
            "_go_on",
            "_repriced",
            "_shortest_rest",
            "refine_stops",
            "retime",
        )
    }
    saved_verify = plan_mod.verify

    def leg_kind(args, kw):
        return "backward pricing" if kw.get("stop_when") is not None or kw.get("stop_at_first") else "leg searches"

    try:
        route_mod.build_graph = ph.wrap("graph build", saved["build_graph"])
        route_mod.ring_layers = ph.wrap("ring candidates", saved["ring_layers"])
        route_mod.free_arcs = ph.wrap("ring candidates", saved["free_arcs"])
        route_mod._leg = ph.wrap("", saved["_leg"], leg_kind)
        # A leg search gone on to a wider cutoff, a backward search priced anew.
        route_mod._go_on = ph.wrap("leg searches", saved["_go_on"])
        route_mod._repriced = ph.wrap("backward pricing", saved["_repriced"])
        # The point-to-point searches that bound a tour's rest are leg searches too.
        route_mod._shortest_rest = ph.wrap("leg searches", saved["_shortest_rest"])
        route_mod.refine_stops = ph.wrap("refinement", saved["refine_stops"])
        route_mod.retime = ph.wrap("refinement", saved["retime"])
        plan_mod.verify = ph.wrap("validation", saved_verify)
        t0 = time.perf_counter()
        result = Planner(scene).plan(points, objective=objective)
        total = time.perf_counter() - t0
    finally:
        for name, fn in saved.items():
            setattr(route_mod, name, fn)
        plan_mod.verify = saved_verify
    return {"total_s": total, "phases": dict(ph.times), "length": result.length, "time": result.time}


def _worker(scene_ref: str, route: str, objective: str) -> dict:
    res = subprocess.run(
        [sys.executable, str(Path(__file__)), "--worker", scene_ref, route, objective],
        check=True,
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def _fmt(s: float) -> str:
    return f"{s * 1000:.0f} ms" if s < 1 else f"{s:.2f} s"


def run(runs: int, big: bool, log: Callable[[str], None] = print, skip: Sequence[str] = ()) -> str:
    queries = [q for q in list(GOALS) + (list(BIG) if big else []) if not any(w in q[0] for w in skip)]
    lines = []
    with tempfile.TemporaryDirectory(prefix="arcpath-tours-") as tmp_name:
        tmp = Path(tmp_name)
        refs = [_scene_file(tmp, n, size, seed) for _, n, size, seed, *_ in queries]
        log("in-process breakdown ...")
        rows = []
        for (label, *_, route, objective, _goal), ref in zip(queries, refs):
            if label in BIG_LABELS:
                continue
            rows.append(_worker(ref, route, objective))
            log(f"  {label}: {json.dumps(rows[-1])}")
        lines += [
            "### Where a tour's time goes",
            "",
            "One planning call on a fresh `Planner` (graph built in the call), in a fresh process per query, "
            "exclusive time per phase:",
            "",
            "| query | " + " | ".join(PHASES) + " | total | length (u) | time (s) |",
            "|---|" + "---:|" * (len(PHASES) + 3),
        ]
        for (label, *_), r in zip(queries, rows):
            lines.append(
                f"| {label} | "
                + " | ".join(_fmt(r["phases"][p]) for p in PHASES)
                + f" | {_fmt(r['total_s'])} | {r['length']:.4f} | {r['time']:.4f} |"
            )
        commands = [("`python -c pass`", [sys.executable, "-c", "pass"], 1)]
        for (label, _n, _s, _seed, route, objective, _g), ref in zip(queries, refs):
            argv = [*_arcpath(), "plan", "--scene", ref, "--route", *route.split(), "--json"]
            if objective != "length":
                argv += ["--objective", objective]
            commands.append((label, argv, 1 if label in BIG_LABELS else runs))
        times: list[list[tuple[float, float]]] = [[] for _ in commands]
        log(f"whole processes: {runs} rounds (+1 warm-up) ...")
        for k in range(runs + 1):  # round 0 warms up and is not recorded
            for i, (label, argv, _runs) in enumerate(commands):
                if label in BIG_LABELS and k != 1:
                    continue  # the big queries run once
                t = time_process(argv)
                if k > 0:
                    times[i].append(t)
            log(f"  round {k} done")
    base = statistics.median(w for w, _ in times[0])
    lines += [
        "",
        "### Whole processes",
        "",
        f"`arcpath plan --scene FILE --route ... --json`, medians of {runs} rounds after a warm-up round "
        "(the 10,000-obstacle queries: one run each), the commands taking turns round by round; peak RSS is the "
        "process's own (`ru_maxrss`). Ratio: to `python -c pass` in the same rounds.",
        "",
        "| query | median | ratio to `python -c pass` | peak RSS | goal | met |",
        "|---|---:|---:|---:|---:|---|",
    ]
    goals = {q[0]: q[6] for q in queries}
    for (label, _argv, _n), ts in zip(commands, times):
        med = statistics.median(w for w, _ in ts)
        rss = max(r for _, r in ts)
        goal = goals.get(label)
        met = "" if goal is None else ("yes" if med < goal else "**no**")
        lines.append(
            f"| {label} | {_fmt(med)} | {med / base:.1f}× | {rss:.0f} MB | "
            f"{'' if goal is None else f'< {goal:g} s'} | {met} |"
        )
    load = os.getloadavg()
    lines += ["", f"Load average at the end: {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} (2 shared cores)."]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="arcpath tour speed benchmark")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--big", action="store_true", help="add the 10,000-obstacle queries (a few minutes)")
    ap.add_argument(
        "--skip",
        action="append",
        default=[],
        metavar="TEXT",
        help="leave out the queries whose label contains TEXT (repeatable)",
    )
    ap.add_argument("--out", type=Path, help="also write the markdown here, under a header (docs/tour_speed.md)")
    ap.add_argument("--worker", nargs=3, metavar=("SCENE", "ROUTE", "OBJECTIVE"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(breakdown(*args.worker)))
        return 0
    body = run(args.runs, args.big, log=lambda s: print(s, file=sys.stderr, flush=True), skip=args.skip)
    print(body)
    if args.out is not None:
        args.out.write_text(header() + body, encoding="utf-8")
    return 0


def header() -> str:
    """The generated file's title and provenance."""
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=REPO)
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    return (
        "# Tours and the time objective at scale\n\n"
        "<!-- Generated by `python bench/tour_speed.py --out docs/tour_speed.md`; do not edit by hand. -->\n"
        f"Generated on {stamp}, commit `{commit.stdout.strip() or '?'}`. Wall-clock medians on a shared "
        "2-core machine; ratios compare runs made in this same run.\n\n"
    )


if __name__ == "__main__":
    sys.exit(main())
