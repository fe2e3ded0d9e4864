"""How fast a simulated run is on this machine, with and without its recording.

Plans the seed task (default ``O -> A``, shortest) once, then simulates it
with :func:`arcpath.session.simulate_plan` at the default 240 Hz physics step,
alternating runs without a recording and with one (``.rrd`` to a temporary
directory, opened, written and finished inside the timed call), so a change
in the machine's load hits both alike. Reports the median wall times, the
real-time factor (simulated s per wall s, without recording), the recording
overhead ratio (target <= 1.3x) and the ``.rrd`` size (target <= 5 MB).

Then the recordings' growth: one robot driving a straight strip and a fleet of
two robots on parallel lanes of it, recorded for runs of 100, 400 and 1600 s
(``--lengths``), in one table of bytes per simulated second, on disk and as
Arrow data (what the viewer holds in memory). Linear growth keeps each
column flat; the target is a 1600 s run within 1.25x of the 100 s one.

Times are wall-clock on a shared machine (the load average is printed);
there are no pass/fail assertions. The process's CPU time (all its threads,
rerun's writer threads included) is printed beside them, and the ratio of the
fastest runs of each kind (the least disturbed by other jobs).

Run: ``.venv/bin/python bench/sim_speed.py [--runs 5] [--route O A] [--objective length] [--lengths 100 400 1600]``
(``--lengths`` with no value skips the growth table).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

__all__ = ["GROWTH_TARGET", "OVERHEAD_TARGET", "SIZE_TARGET_MB", "growth_table", "main"]

#: Recording overhead target: wall time with recording / without.
OVERHEAD_TARGET = 1.3
#: Recording size target (MB, 10^6 bytes).
SIZE_TARGET_MB = 5.0
#: Growth target: bytes per simulated second of the longest run / of the shortest.
GROWTH_TARGET = 1.25


def _arrow_bytes(path: Path) -> int:
    """Bytes of every chunk of a recording as Arrow data (what the viewer holds in memory)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    return sum(chunk.to_record_batch().nbytes for chunk in reader.stream(store=reader.recordings()[0]))


def growth_table(lengths: Sequence[float], tmp: Path) -> list[str]:
    """Markdown rows: bytes per simulated second of a single run and of a two-robot fleet, each
    driving a straight strip for about each of ``lengths`` s (at 5 u/s), on disk and in Arrow."""
    from arcpath.planner.fleet import FleetParams, FleetRobot, plan_fleet
    from arcpath.planner.geometry import Line
    from arcpath.planner.geometry import Path as LinePath
    from arcpath.planner.scene import Scene
    from arcpath.sim import simulate
    from arcpath.sim.fleet import simulate_fleet
    from arcpath.sim.recording import RunRecorder
    from arcpath.sim.recording.fleet import record_fleet

    rows = []
    per_s: dict[str, list[tuple[float, float]]] = {"single": [], "fleet": []}
    for target in lengths:
        strip = 5.0 * target
        scene = Scene("strip", (-20.0, -40.0, strip + 20.0, 40.0), 5.0, 5.0)
        out = tmp / f"single{target:g}.rrd"
        rec = RunRecorder(out)
        run = simulate(scene, LinePath((Line((0.0, 0.0), (strip, 0.0)),)), recorder=rec)
        rec.finish()
        disk, arrow = out.stat().st_size, _arrow_bytes(out)
        per_s["single"].append((disk / run.time, arrow / run.time))
        rows.append(
            f"| single robot | {run.time:.1f} s | {disk / 1e6:.2f} MB | {disk / run.time / 1e3:.1f} kB/s "
            f"| {arrow / 2**20:.2f} MiB | {arrow / run.time / 1e3:.1f} kB/s |"
        )
        robots = [
            FleetRobot("north", ("w", "e"), ((0.0, 15.0), (strip, 15.0))),
            FleetRobot("south", ("e", "w"), ((strip, -15.0), (0.0, -15.0))),
        ]
        plan = plan_fleet(scene, robots, 6.0, params=FleetParams(alternatives=0))
        result = simulate_fleet(plan)
        out = record_fleet(tmp / f"fleet{target:g}.rrd", plan, result)
        disk, arrow = out.stat().st_size, _arrow_bytes(out)
        per_s["fleet"].append((disk / result.makespan, arrow / result.makespan))
        rows.append(
            f"| fleet of 2 | {result.makespan:.1f} s | {disk / 1e6:.2f} MB | {disk / result.makespan / 1e3:.1f} kB/s "
            f"| {arrow / 2**20:.2f} MiB | {arrow / result.makespan / 1e3:.1f} kB/s |"
        )
    for kind, values in per_s.items():
        disk_ratio = values[-1][0] / values[0][0]
        arrow_ratio = values[-1][1] / values[0][1]
        met = "yes" if max(disk_ratio, arrow_ratio) <= GROWTH_TARGET else "**no**"
        rows.append(
            f"| {kind}: longest / shortest | | | {disk_ratio:.2f}x | | {arrow_ratio:.2f}x "
            f"(target <= {GROWTH_TARGET:g}x: {met}) |"
        )
    return rows


def _s(x: float) -> str:
    return f"{x:.3f} s"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="runs of each kind (default 5)")
    ap.add_argument("--route", nargs="+", default=["O", "A"], metavar="POINT", help="route (default: O A)")
    ap.add_argument("--objective", choices=("length", "time"), default="length")
    ap.add_argument(
        "--lengths",
        type=float,
        nargs="*",
        default=[100.0, 400.0, 1600.0],
        metavar="S",
        help="run lengths (s) of the recording growth table (default: 100 400 1600; none: skip it)",
    )
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be >= 1")

    from report import cpu_count_text, load_average

    from arcpath.commands.common import DEFAULT_SCENE, resolve_route
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene
    from arcpath.session import simulate_plan
    from arcpath.sim.params import SimParams

    scene = load_scene(DEFAULT_SCENE)
    labels, points = resolve_route(scene, args.route)
    plan = Planner(scene).plan(points, labels=labels, objective=args.objective)
    params = SimParams()  # 240 Hz physics, 60 Hz control

    plain: list[float] = []
    recorded: list[float] = []
    sim_wall: list[float] = []
    sizes: list[int] = []
    cpu_plain: list[float] = []
    cpu_recorded: list[float] = []
    task = None
    with tempfile.TemporaryDirectory(prefix="arcpath-bench-") as tmp:
        simulate_plan(plan, sim_params=params)  # warm-up: imports, caches
        simulate_plan(plan, sim_params=params, rrd_path=Path(tmp) / "warm.rrd")
        for k in range(args.runs):
            cpu0 = time.process_time()
            task = simulate_plan(plan, sim_params=params)
            cpu_plain.append(time.process_time() - cpu0)
            if not task.clean:
                raise SystemExit(f"the run is not clean: {task.failure_reason()}")
            plain.append(task.wall_time)
            cpu0 = time.process_time()
            rec = simulate_plan(plan, sim_params=params, rrd_path=Path(tmp) / f"run{k}.rrd")
            cpu_recorded.append(time.process_time() - cpu0)
            recorded.append(rec.wall_time)
            sim_wall.append(rec.sim.wall_time)
            sizes.append(rec.recording.stat().st_size)
    assert task is not None
    r = task.sim
    t_plain = statistics.median(plain)
    t_rec = statistics.median(recorded)
    rtf = r.time / t_plain
    ratio = t_rec / t_plain
    size_mb = max(sizes) / 1e6

    cpus = cpu_count_text()
    load = load_average()
    print(f"## arcpath simulation speed ({scene.name}, {' -> '.join(labels)}, {args.objective})\n")
    print(
        f"- {r.steps} physics steps at {1 / params.dt:g} Hz (control {params.control_rate:g} Hz), "
        f"{r.time:.3f} s simulated (planned {plan.time:.3f} s), {args.runs} runs of each kind"
    )
    print(f"- CPUs: {cpus}; load average (1, 5, 15 min): {load}")
    print(f"- Python {platform.python_version()}, {platform.platform()}\n")
    print("| measure | value | median of | min | max | target | met |")
    print("|---|---:|---:|---:|---:|---|---|")
    print(f"| wall time, no recording | {_s(t_plain)} | {len(plain)} | {_s(min(plain))} | {_s(max(plain))} | | |")
    print(
        f"| wall time, recording (open + write + finish) | {_s(t_rec)} | {len(recorded)} | {_s(min(recorded))} "
        f"| {_s(max(recorded))} | | |"
    )
    print(
        f"| of which inside `simulate()` | {_s(statistics.median(sim_wall))} | {len(sim_wall)} "
        f"| {_s(min(sim_wall))} | {_s(max(sim_wall))} | | |"
    )
    for label, cpu in (("CPU time, no recording", cpu_plain), ("CPU time, recording", cpu_recorded)):
        mid, lo, hi = _s(statistics.median(cpu)), _s(min(cpu)), _s(max(cpu))
        print(f"| {label} (process, all threads) | {mid} | {len(cpu)} | {lo} | {hi} | | |")
    print(f"| real-time factor (no recording) | {rtf:.0f}x | | | | | |")
    print(
        f"| recording overhead (with / without) | {ratio:.2f}x | | | | <= {OVERHEAD_TARGET:g}x "
        f"| {'yes' if ratio <= OVERHEAD_TARGET else '**no**'} |"
    )
    cpu_ratio = statistics.median(cpu_recorded) / statistics.median(cpu_plain)
    print(f"| recording overhead in CPU time (with / without) | {cpu_ratio:.2f}x | | | | | |")
    fastest = min(recorded) / min(plain)
    print(f"| recording overhead of the fastest runs (min with / min without) | {fastest:.2f}x | | | | | |")
    print(
        f"| .rrd size | {size_mb:.2f} MB | | | | <= {SIZE_TARGET_MB:g} MB "
        f"| {'yes' if size_mb <= SIZE_TARGET_MB else '**no**'} |"
    )
    if args.lengths:
        print("\n### Recording size per simulated second (a straight strip at 5 u/s)\n")
        print("| run | simulated | on disk | per s | Arrow (viewer) | per s |")
        print("|---|---:|---:|---:|---:|---:|")
        with tempfile.TemporaryDirectory(prefix="arcpath-bench-") as tmp:
            for row in growth_table(sorted(args.lengths), Path(tmp)):
                print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
