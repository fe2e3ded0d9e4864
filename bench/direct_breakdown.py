"""Where a direct query's time goes on a large floor, in one process.

Loads a scene file (``arcpath scene random --obstacles 10000 --size 12000
--seed 1`` by default, made in a temporary folder), then plans O -> Z on a
fresh ``Planner`` with the checker on, timing these phases by wrapping the
functions that do them (exclusive time: a call inside another is counted once,
in the inner one):

* **scene load**: ``load_scene`` (TOML parsing and validation);
* **graph build**: ``build_graph`` (circles, the obstacle index);
* **free arcs**: free arcs of the circles the search reaches;
* **expansion**: a lazy expansion's candidate tangents (``QueryGraph._expand``:
  grid cells, window, blocked directions, bulk pruning, tangent geometry);
* **clearance tests**: ``QueryGraph.validate`` (the exact ``segments_clear``
  of the candidates the search takes);
* **search, rest**: the rest of the A* loop;
* **checker**: the independent check of the answer.

Also prints the CPU time, the peak resident set and the answer.

Run: ``.venv/bin/python bench/direct_breakdown.py [--scene FILE] [--route "O Z"]``
(a 10,000-obstacle floor takes tens of seconds; run one at a time). Prints
markdown; there are no pass/fail assertions.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from report import PhaseTimer

__all__ = ["PHASES", "main", "measure"]

#: What :func:`measure` reports, in order.
PHASES = ("scene load", "graph build", "free arcs", "expansion", "clearance tests", "search, rest", "checker")


def measure(scene_path: str, route: str) -> dict:
    """One load and one planning call, timed by phase."""
    from arcpath.planner import graph as graph_mod
    from arcpath.planner import plan as plan_mod
    from arcpath.planner import route as route_mod
    from arcpath.planner import scene_io
    from arcpath.planner import search as search_mod

    ph = PhaseTimer(PHASES)
    patches = [
        (scene_io, "load_scene", "scene load"),
        (route_mod, "build_graph", "graph build"),
        (graph_mod.FreeArcsTable, "__getitem__", "free arcs"),
        (search_mod.QueryGraph, "_expand", "expansion"),
        (search_mod.QueryGraph, "validate", "clearance tests"),
        (search_mod, "_search", "search, rest"),
        (plan_mod, "verify", "checker"),
    ]
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in patches]
    try:
        for (owner, name, phase), (_, _, fn) in zip(patches, saved):
            setattr(owner, name, ph.wrap(phase, fn))
        t0, c0 = time.perf_counter(), time.process_time()
        scene = scene_io.load_scene(scene_path)
        result = plan_mod.Planner(scene).plan([scene.point(p) for p in route.split()])
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"wall_s": wall, "cpu_s": cpu, "phases": ph.times, "rss_mb": rss_mb, "length": result.length}


def _default_scene(tmp: Path) -> str:
    path = tmp / "random-10000-12000-1.toml"
    script = Path(sys.executable).with_name("arcpath")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "arcpath"]
    args = ["scene", "random", "--obstacles", "10000", "--size", "12000", "--seed", "1", "--out", str(path)]
    subprocess.run([*cmd, *args], check=True, capture_output=True)
    return str(path)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="where a direct query's time goes on a large floor")
    ap.add_argument("--scene", help="scene file (default: 10,000 obstacles on 12,000 x 12,000, seed 1)")
    ap.add_argument("--route", default="O Z")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="arcpath-breakdown-") as tmp:
        scene = args.scene or _default_scene(Path(tmp))
        r = measure(scene, args.route)
    load = os.getloadavg()[0]
    print(
        f"`{Path(scene).name if args.scene else 'random 10000 / 12000 / seed 1'}`, route {args.route}, one process "
        f"(imports not counted), load average {load:.1f} on 2 shared cores: {r['wall_s']:.2f} s wall, "
        f"{r['cpu_s']:.2f} s CPU, peak RSS {r['rss_mb']:.0f} MB, length {r['length']:.4f} u.\n"
    )
    print("| phase | wall | share |")
    print("|---|---:|---:|")
    for phase in PHASES:
        t = r["phases"][phase]
        print(f"| {phase} | {t:.2f} s | {100 * t / r['wall_s']:.0f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
