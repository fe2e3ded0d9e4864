"""Mutation testing: does the suite notice small deliberate bugs?

A fixed list of mutations (one small edit each) to the code that decides
whether a path or a run is safe: ``planner/checker.py``, ``sim/monitors.py``,
``sim/world.py``, ``controllers/``, ``sim/disturb.py`` (and the run loop's use of it) and
``sim/recording/``. For each one the
script copies the package into a temporary directory, applies the edit there
(the working tree is never touched), runs the tests that cover that module
against the copy and records whether they failed ("killed") or passed
("survived"). It prints one line per mutation and the survival rate, and
exits 1 when a mutation survives or no longer applies (its text is gone from
the source: the list must be kept up to date), else 0.

Run with ``make mutate`` (not part of ``make test``)::

    python tools/mutate.py            # every mutation
    python tools/mutate.py -k checker # those whose id contains "checker"
    python tools/mutate.py --list     # the list only

How the copy is imported: the editable install of ``arcpath`` maps the
import name to this checkout through a finder that Python consults after
``sys.path``; in the copy, ``arcpath/`` holds links to the copied
``planner/``, ``sim/``, ... and the copy's directory is put first on
``PYTHONPATH``, so the tests (and any subprocess they start) import the
mutated copy.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["MUTATIONS", "Mutation", "main", "run_mutation"]

REPO = Path(__file__).resolve().parents[1]

#: Top-level folders installed as ``arcpath.<name>`` (pyproject's package-dir).
SUBPACKAGES = ("planner", "controllers", "sim", "scenes")

CHECKER_TESTS = ("tests/test_checker.py", "tests/test_checker_limits.py")
MONITOR_TESTS = ("tests/test_sim.py", "tests/test_sim_limits.py")
CONTROLLER_TESTS = ("tests/test_controllers.py", "tests/test_sim.py", "tests/test_sim_limits.py")
DISTURB_TESTS = ("tests/test_disturb.py",)
SLIP_TESTS = ("tests/test_slip_detect.py", "tests/test_pose_filter.py")
RECORDING_TESTS = ("tests/test_recording.py", "tests/test_recording_metrics.py")


@dataclass(frozen=True, slots=True)
class Mutation:
    """Replace the one occurrence of ``old`` in ``file`` by ``new``; ``tests`` must then fail."""

    id: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]


def _m(id_: str, file: str, old: str, new: str, tests: tuple[str, ...]) -> Mutation:
    return Mutation(id_, file, old, new, tests)


MUTATIONS: tuple[Mutation, ...] = (
    # --- planner/checker.py: every rule and every tolerance
    _m(
        "checker: join tolerance x1e4",
        "planner/checker.py",
        "findings = _join_findings(segs, tol.join)",
        "findings = _join_findings(segs, tol.join * 1e4)",
        CHECKER_TESTS,
    ),
    _m(
        "checker: heading tolerance x1e4",
        "planner/checker.py",
        "            if diff > tol.heading:",
        "            if diff > tol.heading * 1e4:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: heading check skipped",
        "planner/checker.py",
        "        findings += _heading_findings(segs, tol)",
        "        findings += []",
        CHECKER_TESTS,
    ),
    _m(
        "checker: radius tolerance x1e4",
        "planner/checker.py",
        "        elif stored < r_min - tol.geometry:",
        "        elif stored < r_min - tol.geometry * 1e4:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: full-turn sweep allowed",
        "planner/checker.py",
        "        if abs(s.sweep) > _TWO_PI + tol.angle:",
        "        if abs(s.sweep) > _TWO_PI + 1e-3:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: clearance tolerance x1e4",
        "planner/checker.py",
        "    if d < clearance - clear_tol:",
        "    if d < clearance - clear_tol * 1e4:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: clearance compared with <=",
        "planner/checker.py",
        "    if d < clearance - clear_tol:",
        "    if d <= clearance - 2 * clear_tol:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: entering at clearance 0 ignored",
        "planner/checker.py",
        "    if clearance <= clear_tol and d <= clear_tol:",
        "    if False:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: disc distance without its radius",
        "planner/checker.py",
        "        return max(d - radius, 0.0), q\n",
        "        return max(d - 0.9 * radius, 0.0), q\n",
        CHECKER_TESTS,
    ),
    _m(
        "checker: arc-edge common normal dropped",
        "planner/checker.py",
        "                    cands.append((abs(rho - s.r), _on_circle(s, ang)))\n        # Crossings",
        "                    pass\n        # Crossings",
        CHECKER_TESTS,
    ),
    _m(
        "checker: arc sweep test off by a sign",
        "planner/checker.py",
        "    return (a0 - angle) % _TWO_PI <= -sweep",
        "    return (angle - a0) % _TWO_PI <= -sweep",
        CHECKER_TESTS,
    ),
    _m(
        "checker: bounds tolerance x1e4",
        "planner/checker.py",
        "        if worst > geometry_tol:",
        "        if worst > geometry_tol * 1e4:",
        CHECKER_TESTS,
    ),
    _m(
        "checker: arc bounds from its ends only",
        "planner/checker.py",
        "    return _arc_extreme_points(s) if s.is_arc else [s.p0, s.p1]",
        "    return [s.p0, s.p1]",
        CHECKER_TESTS,
    ),
    _m(
        "checker: waypoint tolerance x1e4",
        "planner/checker.py",
        "    findings += _waypoint_findings(segs, [(float(w[0]), float(w[1])) for w in route], tol.waypoint)",
        "    findings += _waypoint_findings(segs, [(float(w[0]), float(w[1])) for w in route], tol.waypoint * 1e4)",
        CHECKER_TESTS,
    ),
    _m(
        "checker: waypoint order ignored",
        "planner/checker.py",
        "        hit = _first_visit(segs, w, seg_i, s_from, tol)",
        "        hit = _first_visit(segs, w, 0, 0.0, tol)",
        CHECKER_TESTS,
    ),
    _m(
        "checker: path ends not checked",
        "planner/checker.py",
        "    findings = _end_findings(segs, route, tol)",
        "    findings = []",
        CHECKER_TESTS,
    ),
    _m(
        "checker: STRtree window without the clearance",
        "planner/checker.py",
        "    reach = max(upper, clearance) + clear_tol + 1e-9 * (1.0 + upper)",
        "    reach = 0.0",
        CHECKER_TESTS,
    ),
    # --- sim/monitors.py
    _m(
        "monitors: rollover threshold 40 % looser",
        "sim/monitors.py",
        "    over = speed > limit + tol",
        "    over = speed > 1.4 * limit + tol",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: rollover tolerance x1e4",
        "sim/monitors.py",
        "    over = speed > limit + tol",
        "    over = speed > limit + 1e4 * tol",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: turn radius from omega alone",
        "sim/monitors.py",
        "    out[turning] = np.abs(speed[turning]) / omega[turning]",
        "    out[turning] = 1.0 / omega[turning]",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: clearance tolerance ignored",
        "sim/monitors.py",
        "        low = dist < self.required - self.tol",
        "        low = dist < self.required - 1.0",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: disc clearance without its radius",
        "sim/monitors.py",
        "            d = np.maximum(d - self._circ[None, :, 2], 0.0)",
        "            d = np.maximum(d, 0.0)",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: tracking bound doubled",
        "sim/monitors.py",
        "        bad = np.flatnonzero(~(err <= self.bound))",
        "        bad = np.flatnonzero(~(err <= 2 * self.bound))",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: NaN state not invalid",
        "sim/monitors.py",
        "    return ~finite | (np.abs(speed) > max_speed)",
        "    return np.abs(speed) > max_speed",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: episodes restart every step",
        "sim/monitors.py",
        "    return np.flatnonzero(flags & ~before)",
        "    return np.flatnonzero(flags)",
        MONITOR_TESTS,
    ),
    _m(
        "monitors: stall allowance doubled",
        "sim/monitors.py",
        "        if behind > self.allowance:",
        "        if behind > 2 * self.allowance:",
        MONITOR_TESTS,
    ),
    # --- sim/world.py (the physics the monitors judge)
    _m(
        "world: no body for disc obstacles",
        "sim/world.py",
        "                shapes = [pymunk.Circle(static, ob.radius, ob.center)]",
        "                shapes = []",
        MONITOR_TESTS,
    ),
    # --- controllers/
    _m(
        "controllers: speed margin ignored",
        "controllers/speed_profile.py",
        "                u = float(speed_law.turn_limit(seg.radius)) * (1.0 - params.speed_margin)",
        "                u = float(speed_law.turn_limit(seg.radius))",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: no braking before an arc",
        "controllers/speed_profile.py",
        "                d = np.maximum(self.arc_start[ahead] - s, 0.0)",
        "                d = np.maximum(self.arc_start[ahead] - s, 0.0) * 100.0",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: commanded-curvature limit off",
        "controllers/speed_profile.py",
        "        v = min(v, curvature_speed_limit(curvature, speed_law, params.radius_margin))",
        "        pass",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: pursuit correction with the wrong sign",
        "controllers/pursuit.py",
        "    return path_curvature + pursuit_curvature(pose, target) - pursuit_curvature(reference, target)",
        "    return path_curvature - pursuit_curvature(pose, target) + pursuit_curvature(reference, target)",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: no feed-forward",
        "controllers/pursuit.py",
        "                turn += seg.sign / seg.radius * overlap",
        "                turn += 0.0",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: goal tolerance ignored",
        "controllers/pursuit.py",
        "        at_end = s >= path.length - tol and math.hypot(pose.x - ex, pose.y - ey) <= tol",
        "        at_end = s >= path.length - tol",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: wheel saturation changes the curvature",
        "controllers/drive.py",
        "        vl, vr = vl * f, vr * f",
        "        vl, vr = min(vl, wheel_max), min(vr, wheel_max)",
        CONTROLLER_TESTS,
    ),
    _m(
        "controllers: track width halved",
        "controllers/drive.py",
        "    half = 0.5 * omega * track_width",
        "    half = 0.25 * omega * track_width",
        CONTROLLER_TESTS,
    ),
    # --- controllers: the slip-aware limit, and sim/disturb.py
    _m(
        "controllers: slip radius for the outer wheel",
        "controllers/speed_profile.py",
        "    return track_width * (2.0 - slip * (1.0 - h)) / (2.0 * (2.0 * h + slip * (1.0 - h)))",
        "    return track_width * (2.0 - slip * (1.0 + h)) / (2.0 * (2.0 * h - slip * (1.0 + h)))",
        DISTURB_TESTS,
    ),
    _m(
        "controllers: slip margin ignored",
        "controllers/speed_profile.py",
        "    if params.slip_margin <= 0.0:\n        return law",
        "    if True:\n        return law",
        DISTURB_TESTS,
    ),
    _m(
        "disturb: both wheels slip alike",
        "sim/disturb.py",
        "        return left * (1.0 - self._loss[0]), right * (1.0 - self._loss[1])",
        "        return left * (1.0 - self._loss[0]), right * (1.0 - self._loss[0])",
        DISTURB_TESTS,
    ),
    _m(
        "disturb: push along the heading",
        "sim/disturb.py",
        "(-side * d.push * math.sin(h), side * d.push * math.cos(h))",
        "(side * d.push * math.cos(h), side * d.push * math.sin(h))",
        DISTURB_TESTS,
    ),
    _m(
        "disturb: heading noise dropped",
        "sim/disturb.py",
        "heading + d.heading_sigma * nh",
        "heading",
        DISTURB_TESTS,
    ),
    _m(
        "run: the monitors judge the noisy pose",
        "sim/run.py",
        "            px, py, heading = self.disturber.observe(px, py, heading)",
        "            px, py, heading = self.disturber.observe(px, py, heading)\n            body.position = (px, py)",
        DISTURB_TESTS,
    ),
    # --- controllers: slip detection, the pose filter, the goal moved off the edge (issue 16)
    _m(
        "controllers: slip detection does not wait for the wheels",
        "controllers/pursuit.py",
        "        steady = big <= 0.5 * lim  # reached half a tick ago or earlier",
        "        steady = True",
        SLIP_TESTS,
    ),
    _m(
        "controllers: slip detection threshold 10x",
        "controllers/pursuit.py",
        "        if slip is not None and slip > p.slip_detect:",
        "        if slip is not None and slip > 10.0 * p.slip_detect:",
        SLIP_TESTS,
    ),
    _m(
        "controllers: detected slip not allowed for",
        "controllers/pursuit.py",
        "            self.speed_law = slip_aware_law(self._law, replace(p, slip_margin=p.slip_allowance))",
        "            self.speed_law = slip_aware_law(self._law, p)",
        SLIP_TESTS,
    ),
    _m(
        "controllers: pose filter gain always 1",
        "controllers/pursuit.py",
        "        gain = prior / (prior + noise)",
        "        gain = 1.0",
        SLIP_TESTS,
    ),
    _m(
        "controllers: goal not moved off the floor's edge",
        "controllers/pursuit.py",
        "        self.goal_shift = edge_goal_shift(path.end, bounds, params.edge_margin)",
        "        self.goal_shift = (0.0, 0.0)",
        SLIP_TESTS,
    ),
    _m(
        "run: a slipping run judged against the plan's schedule",
        "sim/run.py",
        "    return max(pursuit.slip_allowance, disturbance.slip)",
        "    return 0.0",
        SLIP_TESTS,
    ),
    # --- sim/fleet.py: the fleet's monitors are the single robot's
    _m(
        "fleet: no exploding-speed check",
        "sim/fleet.py",
        "    found = check_batch(raw, r.rollover, r.clearance, r.tracking, sim)",
        "    found = check_batch(raw, r.rollover, r.clearance, r.tracking, SimParams(max_speed=1e300))",
        ("tests/test_fleet_sim.py",),
    ),
    _m(
        "fleet: a stopped robot judged again",
        "sim/fleet.py",
        "    if r.stopped:\n        r.batch = []\n",
        "",
        ("tests/test_fleet_sim.py",),
    ),
    # --- sim/recording/
    _m(
        "recording: metrics/clearance + 5",
        "sim/recording/writer.py",
        "                columns=rr.Scalars.columns(scalars=values),",
        '                columns=rr.Scalars.columns(scalars=values + 5.0 if key == "clearance" else values),',
        RECORDING_TESTS,
    ),
    _m(
        "recording: speed series dropped",
        "sim/recording/writer.py",
        "            if key in POSE_KEYS:",
        '            if key in POSE_KEYS or key == "speed":',
        RECORDING_TESTS,
    ),
    _m(
        "recording: robot positions swapped",
        "sim/recording/writer.py",
        '        xy = np.column_stack([cols["x"], cols["y"]])',
        '        xy = np.column_stack([cols["y"], cols["x"]])',
        RECORDING_TESTS,
    ),
    _m(
        "recording: required clearance off by one",
        "sim/recording/writer.py",
        "columns=rr.Scalars.columns(scalars=np.full(2, self._clearance)),",
        "columns=rr.Scalars.columns(scalars=np.full(2, self._clearance + 1.0)),",
        RECORDING_TESTS,
    ),
)


def _copy_tree(dest: Path) -> Path:
    """Copy the checkout's packages and tests to ``dest`` and return it. The
    copied ``arcpath/`` gets links to the copied subpackages, so with ``dest``
    first on ``sys.path`` every ``arcpath.*`` import resolves inside the copy."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis")
    for name in (*SUBPACKAGES, "arcpath", "tests"):
        shutil.copytree(REPO / name, dest / name, ignore=ignore)
    shutil.copy2(REPO / "pyproject.toml", dest / "pyproject.toml")
    for name in SUBPACKAGES:
        (dest / "arcpath" / name).symlink_to(dest / name, target_is_directory=True)
    return dest


def _env(repo: Path) -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(repo), PYTHONDONTWRITEBYTECODE="1")


def run_mutation(m: Mutation, timeout: float) -> tuple[str, float, str]:
    """Apply ``m`` to a fresh copy and run its tests: ("killed" | "survived" |
    "stale" | "timeout", seconds, the last line pytest printed)."""
    source = (REPO / m.file).read_text()
    count = source.count(m.old)
    if count != 1:
        return "stale", 0.0, f"the text to mutate occurs {count} times in {m.file}"
    with tempfile.TemporaryDirectory(prefix="arcpath-mutant-") as tmp:
        repo = _copy_tree(Path(tmp))
        target = repo / m.file
        target.write_text(source.replace(m.old, m.new))
        env = _env(repo)
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *m.tests]
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - t0, f"tests ran over {timeout:g} s"
        took = time.perf_counter() - t0
    lines = [ln for ln in proc.stdout.strip().splitlines() if ln.strip()]
    last = lines[-1] if lines else proc.stderr.strip()[-200:]
    if proc.returncode == 0:
        return "survived", took, last
    if proc.returncode == 1:
        return "killed", took, last
    return "killed", took, f"pytest exit {proc.returncode}: {last}"  # collection/import errors kill too


def _baseline(tests: tuple[str, ...], timeout: float) -> tuple[bool, str]:
    """Do ``tests`` pass on the unmutated copy? (Else every mutant looks killed.)"""
    with tempfile.TemporaryDirectory(prefix="arcpath-mutant-") as tmp:
        repo = _copy_tree(Path(tmp))
        env = _env(repo)
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests]
        proc = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True, timeout=timeout, check=False)
    lines = [ln for ln in proc.stdout.strip().splitlines() if ln.strip()]
    return proc.returncode == 0, lines[-1] if lines else proc.stderr[-200:]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only mutations whose id contains this text (or one of a, b, ...)")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per test run (default 600)")
    ap.add_argument("--no-baseline", action="store_true", help="skip checking that the tests pass unmutated")
    args = ap.parse_args(argv)
    chosen = [m for m in MUTATIONS if any(k in m.id for k in args.k.split(","))]
    if args.list:
        for m in chosen:
            print(f"{m.id}  [{m.file}]")
        return 0
    if not args.no_baseline:
        suites = sorted({t for m in chosen for t in m.tests})
        ok, last = _baseline(tuple(suites), args.timeout)
        print(f"baseline ({' '.join(suites)}): {'pass' if ok else 'FAIL'} - {last}", flush=True)
        if not ok:
            print("the tests fail without any mutation; fix them first", file=sys.stderr)
            return 2
    results = []
    for m in chosen:
        outcome, took, last = run_mutation(m, args.timeout)
        results.append((m, outcome))
        print(
            f"{outcome:8s} {took:6.1f} s  {m.id}  [{m.file}]" + ("" if outcome == "killed" else f"  - {last}"),
            flush=True,
        )
    counted = [o for _, o in results if o in ("killed", "survived", "timeout")]
    survived = [m for m, o in results if o == "survived"]
    stale = [m for m, o in results if o == "stale"]
    rate = len(survived) / len(counted) if counted else 0.0
    print(
        f"\n{len(counted)} mutations run: {len(counted) - len(survived)} killed, {len(survived)} survived "
        f"(survival rate {100.0 * rate:.1f} %); {len(stale)} stale"
    )
    for m in survived:
        print(f"  survivor: {m.id} [{m.file}]")
    for m in stale:
        print(f"  stale (update tools/mutate.py): {m.id} [{m.file}]")
    return 1 if survived or stale else 0


if __name__ == "__main__":
    sys.exit(main())
