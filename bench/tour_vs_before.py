"""The planner now against the planner at an earlier commit, in the same run.

Unpacks ``--before`` (default ``ccb6d29``, the last commit before the
tours-at-scale work) with ``git archive`` into a temporary folder laid out as
the installed ``arcpath`` package, then times, round by round and taking
turns, a fresh process per query that imports arcpath, loads the scene and
plans (``Planner(scene).plan``, checker on) with either the old or this
checkout's code. Prints the medians of wall and CPU time (``time.process_time``, steadier on
a shared machine), their ratios and both answers (which must agree).

Peak resident set per process (``ru_maxrss``) is printed too; ``--big`` adds the
10,000-obstacle direct query (:data:`BIG`).

Run: ``.venv/bin/python bench/tour_vs_before.py [--rounds 3] [--before COMMIT] [--case TEXT ...] [--big]``
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = ["BIG", "CASES", "main", "old_site"]

REPO = Path(__file__).resolve().parents[1]

#: (label, scene: bundled name or ``random:N:SIZE:SEED``, route, objective)
CASES = (
    ("seed tour, time objective", "cumcm2012", "O A B C O", "time"),
    ("seed fastest O→A", "cumcm2012", "O A", "time"),
    ("1000 obstacles on 4000², direct", "random:1000:4000:1", "O Z", "length"),
    ("1000 obstacles on 4000², one waypoint O C Z", "random:1000:4000:1", "O C Z", "length"),
    ("1000 obstacles on 4000², three waypoints O A B C Z", "random:1000:4000:1", "O A B C Z", "length"),
    ("1000 obstacles on 4000² (seed 2), three waypoints O A B C Z", "random:1000:4000:2", "O A B C Z", "length"),
)

#: The issue's 10,000-obstacle direct query, added by ``--big`` (a minute or more per process before).
BIG = ("10,000 obstacles on 12,000², direct", "random:10000:12000:1", "O Z", "length")

_CODE = """
import resource, sys, time
t0 = time.perf_counter()
from arcpath.planner.plan import Planner
from arcpath.planner.scene_io import load_scene
from arcpath.scenes import bundled_scene_path
ref = sys.argv[1]
scene = load_scene(ref if ref.endswith(".toml") else bundled_scene_path(ref))
r = Planner(scene).plan([scene.point(p) for p in sys.argv[2].split()], objective=sys.argv[3])
print(time.perf_counter() - t0, time.process_time(), r.length, r.time, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def old_site(commit: str, into: Path) -> Path:
    """The package ``arcpath`` as of ``commit`` (its top-level folders as subpackages)."""
    src = into / "src"
    src.mkdir()
    archive = subprocess.run(["git", "archive", commit], cwd=REPO, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
    site = into / "site"
    shutil.copytree(src / "arcpath", site / "arcpath")
    for sub in ("planner", "controllers", "sim", "scenes"):
        shutil.copytree(src / sub, site / "arcpath" / sub)
    return site


def _scene(ref: str, tmp: Path) -> str:
    if not ref.startswith("random:"):
        return ref
    _, n, size, seed = ref.split(":")
    path = tmp / f"random-{n}-{size}-{seed}.toml"
    script = Path(sys.executable).with_name("arcpath")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "arcpath"]
    out = subprocess.run(
        [*cmd, "scene", "random", "--obstacles", n, "--size", size, "--seed", seed],
        check=True,
        capture_output=True,
        text=True,
    )
    path.write_text(out.stdout, encoding="utf-8")
    return str(path)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="this checkout's planner against an earlier commit's")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--before", default="ccb6d29")
    ap.add_argument(
        "--case",
        action="append",
        default=[],
        metavar="TEXT",
        help="only the cases whose label contains TEXT (repeatable)",
    )
    ap.add_argument("--big", action="store_true", help="add the 10,000-obstacle direct query (BIG)")
    args = ap.parse_args(argv)
    cases = [c for c in CASES if not args.case or any(w in c[0] for w in args.case)]
    cases += [BIG] if args.big else []
    with tempfile.TemporaryDirectory(prefix="arcpath-before-") as name:
        tmp = Path(name)
        site = old_site(args.before, tmp)
        scenes = [_scene(ref, tmp) for _, ref, _, _ in cases]
        runs: dict[tuple[int, str], list[tuple[float, float, str, float]]] = {}
        for _ in range(args.rounds):
            for i, ((_, _, route, objective), ref) in enumerate(zip(cases, scenes)):
                for who, extra, cwd in (("before", {"PYTHONPATH": str(site)}, tmp), ("now", {}, REPO)):
                    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", **extra)
                    out = subprocess.run(
                        [sys.executable, "-c", _CODE, ref, route, objective],
                        env=env,
                        cwd=cwd,
                        check=True,
                        capture_output=True,
                        text=True,
                    )
                    wall, cpu, length, time_s, rss_kb = out.stdout.split()
                    answer = f"{float(length):.4f} u / {float(time_s):.4f} s"
                    runs.setdefault((i, who), []).append((float(wall), float(cpu), answer, float(rss_kb) / 1024))
    load = os.getloadavg()
    print(
        f"Fresh process per query (imports, scene, plan, checker), medians of {args.rounds} rounds taking turns; "
        f"before = `{args.before}`; load average {load[0]:.1f} on 2 shared cores.\n"
    )
    print(
        "| query | before | now | before / now | CPU before | CPU now | CPU before / now "
        "| peak RSS before | peak RSS now | answer before | answer now |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
    for i, (label, *_rest) in enumerate(cases):
        b, n = (statistics.median(r[0] for r in runs[(i, who)]) for who in ("before", "now"))
        bc, nc = (statistics.median(r[1] for r in runs[(i, who)]) for who in ("before", "now"))
        bm, nm = (statistics.median(r[3] for r in runs[(i, who)]) for who in ("before", "now"))
        print(
            f"| {label} | {b:.2f} s | {n:.2f} s | {b / n:.1f}× | {bc:.2f} s | {nc:.2f} s | {bc / nc:.1f}× "
            f"| {bm:.0f} MB | {nm:.0f} MB | {runs[(i, 'before')][0][2]} | {runs[(i, 'now')][0][2]} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
