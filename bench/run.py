"""Run arcpath's benchmarks and write ``docs/benchmarks.md`` (and ``docs/scaling.png``).

Sections, each measured in this one run so its ratios compare like with like:

1. against OMPL's BIT* and RRT* with a Dubins car (``bench/compare_ompl.py``);
2. as a point robot against pyvisgraph and extremitypathfinder
   (``bench/compare_visgraph.py``): lengths must agree, time ratios;
3. the ant colony against the exact planner (``bench/aco_vs_exact.py``, run if present);
4. scaling of time and memory with the number of obstacles (``bench/scaling.py``);
5. simulation speed against real time (``bench/sim_speed.py``, run if present).

Peers are installed by this script into venvs of their own under
``bench/.venv-*`` (gitignored); they are never dependencies of arcpath. A
peer that cannot be installed is reported with its error and the rest runs.
The report is the script's output: do not edit ``docs/benchmarks.md`` by hand.
Times are wall-clock medians on a shared machine; nothing here passes or fails.

Run: ``.venv/bin/python bench/run.py [--sections ...] [--quick]`` or ``arcpath bench``.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import re
import subprocess
import sys
import time
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
for _p in (str(BENCH), str(REPO)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

__all__ = ["machine_lines", "main", "run_bench"]

OWN_PACKAGES = ("arcpath", "numpy", "shapely", "scipy", "matplotlib", "pymunk")
#: Longest an external benchmark script may run (s).
EXTERNAL_TIMEOUT_S = 600.0


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _memory_gib() -> str:
    try:
        with open("/proc/meminfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return f"{int(line.split()[1]) / 2**20:.1f} GiB"
    except (OSError, ValueError):
        pass
    return "unknown"


def _git(*args: str) -> str:
    try:
        res = subprocess.run(["git", *args], cwd=REPO, check=False, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return res.stdout.strip() if res.returncode == 0 else ""


def _version(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "not installed"


def machine_lines(load_start: str, peer_versions: dict[str, dict]) -> list[str]:
    """The machine and software the numbers were measured on, as markdown bullets."""
    from report import cpu_count_text, cpu_model, load_average

    cpus = cpu_count_text()
    lines = [
        f"- CPU: {cpu_model()}; {cpus} CPUs; memory {_memory_gib()}",
        f"- load average (1, 5, 15 min): {load_start} at the start, {load_average()} at the end (the machine is shared)",
        f"- Python {platform.python_version()} ({platform.python_implementation()}), {platform.platform()}",
        "- arcpath's environment: " + ", ".join(f"{n} {_version(n)}" for n in OWN_PACKAGES),
    ]
    for label, vs in peer_versions.items():
        if vs:
            lines.append(f"- {label} (own venv): " + ", ".join(f"{k} {v}" for k, v in vs.items()))
    return lines


def _demote(text: str, level: int = 3) -> str:
    """Shift markdown headings so the top one is at ``level``."""
    found = [len(m.group(1)) for m in re.finditer(r"^(#+) ", text, flags=re.MULTILINE)]
    if not found:
        return text
    shift = max(0, level - min(found))
    return re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + shift) + " ", text, flags=re.MULTILINE)


def _external(script: str, title: str, args: Sequence[str], missing: str, *, writes: str | None = None):
    """Run ``bench/<script>`` if it exists and include what it reports.

    ``writes`` names the report the script writes by default (under the repo):
    the script then gets ``--out`` a temporary file instead, so the other
    report is left as its owner committed it, and that file is included.
    """
    import tempfile

    from report import Section

    t0 = time.perf_counter()
    path = BENCH / script
    if not path.is_file():
        return Section(title, f"`bench/{script}` is not in this tree; {missing}\n", (), {"missing": True}, 0.0)
    with tempfile.TemporaryDirectory(prefix="arcpath-bench-") as tmp:
        report = Path(tmp) / "report.md"
        argv = [*args, "--out", str(report)] if writes else list(args)
        _log(f"  running bench/{script} {' '.join(argv)}")
        try:
            res = subprocess.run(
                [sys.executable, str(path), *argv],
                check=False,
                cwd=REPO,
                capture_output=True,
                text=True,
                timeout=EXTERNAL_TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            body = f"**`bench/{script}` did not finish in {EXTERNAL_TIMEOUT_S:g} s; no numbers.**\n"
            return Section(title, body, (), {"error": "timeout"}, time.perf_counter() - t0)
        if res.returncode != 0:
            tail = "\n".join(res.stderr.strip().splitlines()[-5:])
            body = f"**`bench/{script}` failed (exit {res.returncode}); no numbers.**\n\n```\n{tail}\n```\n"
            return Section(title, body, (), {"error": tail}, time.perf_counter() - t0)
        text = report.read_text(encoding="utf-8") if writes and report.is_file() else res.stdout
    shown = " ".join(args)
    intro = f"From `python bench/{script}{' ' + shown if shown else ''}`, run by `bench/run.py`"
    intro += f" (the same tables it writes to `{writes}`):" if writes else ":"
    body = intro + "\n\n" + _demote(text)
    return Section(title, body.rstrip() + "\n", (), {"stdout": res.stdout, "text": text}, time.perf_counter() - t0)


def _sim_headline(stdout: str) -> tuple[str, ...]:
    for line in stdout.splitlines():
        if "real-time factor" in line.lower() and line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if len(cells) > 1 and cells[1]:
                return (f"Simulation speed: {cells[0]} {cells[1]} (`bench/sim_speed.py`, section 5)",)
    return ()


def _link(target: Path | None, doc: Path | None) -> str | None:
    """``target`` as the report at ``doc`` should link it."""
    if target is None:
        return None
    return os.path.relpath(target.resolve(), doc.resolve().parent) if doc is not None else str(target)


def run_bench(args: argparse.Namespace) -> int:
    """Run the chosen sections, print the report and write it (see the module docstring)."""
    import compare_ompl
    import compare_visgraph
    import scaling
    from report import Section, load_average

    t_start = time.perf_counter()
    started = dt.datetime.now(dt.UTC)
    load_start = load_average()
    quick = bool(args.quick)
    out = (
        None
        if args.out == "-"
        else Path(args.out)
        if args.out
        else (None if quick else REPO / "docs" / "benchmarks.md")
    )
    plot = (
        None
        if args.plot == "-"
        else Path(args.plot)
        if args.plot
        else (None if quick else REPO / "docs" / "scaling.png")
    )
    for target in (out, plot):
        if target is not None and not target.parent.is_dir():
            raise SystemExit(f"bench/run.py: directory {target.parent} does not exist")
    wanted = set(args.sections)
    sections: dict[str, Section] = {}

    if "ompl" in wanted:
        _log("1. OMPL")
        sections["ompl"] = compare_ompl.run(
            budgets=[0.2] if quick else args.ompl_budgets, seeds=1 if quick else args.ompl_seeds, log=_log
        )
    if "visgraph" in wanted:
        _log("2. visibility-graph peers")
        sections["visgraph"] = compare_visgraph.run(
            sizes=(10,) if quick else (10, 100, 300, 1000), timeout_s=args.peer_timeout, log=_log
        )
    if "aco" in wanted:
        _log("3. ACO against exact")
        quick_aco = ["--seeds", "2", "--scenes", "2", "--scene-seeds", "1", "--large-scenes", "1"]
        sections["aco"] = _external(
            "aco_vs_exact.py",
            "3. Ant colony against exact",
            quick_aco if quick else [],
            "see docs/aco_vs_exact.md.",
            writes="docs/aco_vs_exact.md",
        )
    if "scaling" in wanted:
        _log("4. scaling")
        sections["scaling"] = scaling.run(
            sizes=(10, 30) if quick else (10, 30, 100, 300, 1000),
            repeats=1 if quick else 3,
            process_runs=1 if quick else 3,
            plot_path=plot,
            plot_link=_link(plot, out),
            log=_log,
        )
    if "sim" in wanted:
        _log("5. simulation speed")
        sim = _external(
            "sim_speed.py",
            "5. Simulation speed",
            ["--runs", "1" if quick else "5"],
            "no simulation speed figures in this run.",
        )
        sections["sim"] = Section(sim.title, sim.body, _sim_headline(sim.data.get("stdout", "")), sim.data, sim.seconds)

    total = time.perf_counter() - t_start
    commit = _git("rev-parse", "--short", "HEAD") or "unknown"
    dirty = (
        " (with uncommitted changes to tracked files)" if _git("status", "--porcelain", "--untracked-files=no") else ""
    )
    peer_versions = {}
    if "ompl" in sections:
        peer_versions["OMPL"] = sections["ompl"].data.get("versions", {})
    if "visgraph" in sections:
        peer_versions.update(sections["visgraph"].data.get("versions", {}))
    order = ("ompl", "scaling", "visgraph", "aco", "sim")
    headline = [h for key in order if key in sections for h in sections[key].headline]
    doc = [
        "# arcpath benchmarks",
        "",
        "<!-- Generated by `python bench/run.py` (or `arcpath bench`); do not edit by hand, rerun it. -->",
        (
            f"Generated by `python bench/run.py{' --quick' if quick else ''}` on "
            f"{started.strftime('%Y-%m-%d %H:%M UTC')}, commit `{commit}`{dirty}; the run took {total / 60:.1f} min. "
            "Times are wall-clock medians on a shared machine; ratios compare runs made in this same run."
        ),
        "",
        "## Headline",
        "",
        *[f"- {h}" for h in headline],
        "",
        "## Machine",
        "",
        *machine_lines(load_start, peer_versions),
        "",
    ]
    for key in ("ompl", "visgraph", "aco", "scaling", "sim"):
        if key in sections:
            s = sections[key]
            doc += [f"## {s.title}", "", s.body.rstrip(), "", f"_Section time: {s.seconds:.0f} s._", ""]
    text = "\n".join(doc).rstrip() + "\n"
    print(text)
    if out is not None:
        out.write_text(text, encoding="utf-8")
        _log(f"wrote {out}" + (f" and {plot}" if plot is not None and "scaling" in sections else ""))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from arcpath.commands.bench import add_arguments

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_arguments(ap)
    return run_bench(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
