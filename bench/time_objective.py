"""The time objective's whole-process figures against an earlier commit, in one run.

The issue's goals are whole processes: ``arcpath plan --route O A B C O
--objective time --json`` on the bundled seed scene in under 1 s, and the
fastest O->A (``--route O A --objective time``) in under 1 s. This runs both
commands, and the bare interpreter start ``python -c pass``, round by round
and taking turns between this checkout and ``--before`` (unpacked with ``git
archive`` as the installed ``arcpath`` package, :func:`tour_vs_before.old_site`),
each a fresh ``python -m arcpath`` process. It prints the medians of the wall
time and of the CPU time (user + system, from ``os.wait4``: less sensitive than
the wall time to the other jobs on a shared machine), their ratios, the
answers (length u / time s from the JSON; they must agree to the 4th
decimal) and the load average. There are no pass/fail assertions.

Run: ``.venv/bin/python bench/time_objective.py [--rounds 7] [--before COMMIT]``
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
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tour_vs_before import old_site

__all__ = ["QUERIES", "main", "run_once"]

#: (label, route) on the bundled seed scene, objective time.
QUERIES = (
    ("seed tour O→A→B→C→O, --objective time", "O A B C O"),
    ("fastest O→A, --objective time", "O A"),
)


def run_once(argv: Sequence[str], env: dict, cwd: Path) -> tuple[float, float, str]:
    """Wall time (s), CPU time (s, user + system) and stdout of one run of ``argv``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=cwd)
    out = proc.stdout.read().decode() if proc.stdout else ""
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        err = proc.stderr.read().decode() if proc.stderr else ""
        raise SystemExit(f"{' '.join(argv)} failed: {err.strip()[-300:]}")
    return wall, usage.ru_utime + usage.ru_stime, out


def _answer(out: str) -> str:
    d = json.loads(out)
    return f"{d['length']:.4f} u / {d['time']:.4f} s"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="the time objective's whole processes, now against an earlier commit")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument(
        "--before", default="ac35434", help="commit to compare with (default: main before issue 14's refinement work)"
    )
    args = ap.parse_args(argv)
    runs: dict[tuple[str, str], list[tuple[float, float, str]]] = {}
    with tempfile.TemporaryDirectory(prefix="arcpath-before-") as name:
        tmp = Path(name)
        site = old_site(args.before, tmp)
        now = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        envs = {"before": dict(now, PYTHONPATH=str(site)), "now": now}
        for _ in range(args.rounds):
            runs.setdefault(("python -c pass", ""), []).append(
                run_once([sys.executable, "-c", "pass"], envs["now"], tmp)
            )
            for label, route in QUERIES:
                cmd = [
                    sys.executable,
                    "-m",
                    "arcpath",
                    "plan",
                    "--route",
                    *route.split(),
                    "--objective",
                    "time",
                    "--json",
                ]
                for who, env in envs.items():
                    runs.setdefault((label, who), []).append(run_once(cmd, env, tmp))
    load = os.getloadavg()
    print(
        f"Whole processes (`python -m arcpath plan ... --json`), medians of {args.rounds} rounds taking turns; "
        f"before = `{args.before}`; load average {load[0]:.1f} / {load[1]:.1f} (1 / 5 min) on 2 shared cores.\n"
    )
    bare = runs[("python -c pass", "")]
    print(
        f"`python -c pass`: {statistics.median(w for w, _, _ in bare):.3f} s wall, "
        f"{statistics.median(c for _, c, _ in bare):.3f} s CPU\n"
    )
    print("| query | wall before | wall now | ratio | CPU before | CPU now | ratio | answer before | answer now |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---|")
    for label, _ in QUERIES:
        b, n = runs[(label, "before")], runs[(label, "now")]
        wb, wn = statistics.median(w for w, _, _ in b), statistics.median(w for w, _, _ in n)
        cb, cn = statistics.median(c for _, c, _ in b), statistics.median(c for _, c, _ in n)
        print(
            f"| {label} | {wb:.2f} s | {wn:.2f} s | {wb / wn:.1f}× | {cb:.2f} s | {cn:.2f} s | {cb / cn:.1f}× "
            f"| {_answer(b[0][2])} | {_answer(n[0][2])} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
