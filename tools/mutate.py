"""Mutation testing: does the suite notice small deliberate bugs?

A fixed list of mutations (one small edit each) to the code that decides
whether a path or a run is safe: ``planner/checker.py``, ``sim/monitors.py``,
``sim/world.py``, ``controllers/``, ``sim/disturb.py`` (and the run loop's use of it),
``sim/recording/``, what ``clean`` means (``sim/types.py``), the fleet planner
(``planner/fleet/sipp.py``: reservations, bounds, dependencies) and its execution
(``sim/fleet.py``), the drive profile (``planner/profile.py``), the Monte Carlo
(``arcpath/montecarlo.py``) and the scene loader (``planner/scene_io.py``).
For each one the
script copies the package into a temporary directory, applies the edit there
(the working tree is never touched), runs the tests that cover that module
against the copy and records whether they failed ("killed") or passed
("survived"). It prints one line per mutation and the survival rate, and
exits 1 when a mutation survives, else 0.

A *stale* mutation (its text no longer occurs exactly once in the source) is
an error: the script lists every stale one of those selected and exits 2
before running anything; ``tests/test_mutations.py`` checks the same in
``make test``, so a change that moves the code must update the list.

Run with ``make mutate`` (not part of ``make test``)::

    python tools/mutate.py                      # every mutation
    python tools/mutate.py -k checker           # those whose id contains "checker"
    python tools/mutate.py -k fleet-plan:,fleet-sim:  # either text
    python tools/mutate.py --list               # the list only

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

__all__ = ["MUTATIONS", "Mutation", "main", "run_mutation", "stale_reason"]

REPO = Path(__file__).resolve().parents[1]

#: Top-level folders installed as ``arcpath.<name>`` (pyproject's package-dir).
SUBPACKAGES = ("planner", "controllers", "sim", "scenes")

CHECKER_TESTS = ("tests/test_checker.py", "tests/test_checker_limits.py")
MONITOR_TESTS = ("tests/test_sim.py", "tests/test_sim_limits.py")
CONTROLLER_TESTS = ("tests/test_controllers.py", "tests/test_sim.py", "tests/test_sim_limits.py")
DISTURB_TESTS = ("tests/test_disturb.py",)
SLIP_TESTS = ("tests/test_slip_detect.py", "tests/test_pose_filter.py")
RECORDING_TESTS = ("tests/test_recording.py", "tests/test_recording_metrics.py")
FLEET_PLAN_TESTS = ("tests/test_fleet.py", "tests/test_reservations.py")
FLEET_SIM_TESTS = ("tests/test_fleet_trace.py", "tests/test_fleet_sim.py")
SHIFT_SIM_TESTS = ("tests/test_shift_sim.py",)
PROFILE_TESTS = ("tests/test_profile.py", "tests/test_profile_joints.py")
MONTE_CARLO_TESTS = ("tests/test_disturb.py",)
SCENE_IO_TESTS = ("tests/test_scene_io.py", "tests/test_scene_limits.py")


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
        "        shapes = [pymunk.Circle(static, ob.radius, ob.center)]",
        "        shapes = []",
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
    # --- sim/types.py: what "clean" means
    _m(
        "sim: clean ignores overspeeds",
        "sim/types.py",
        "            and self.overspeeds == 0\n",
        "",
        ("tests/test_fleet_trace.py", *MONITOR_TESTS),
    ),
    # --- planner/fleet/sipp.py: the fleet's reservations, bounds and dependencies (issue 23)
    _m(
        "fleet-plan: reservation one step late",
        "planner/fleet/sipp.py",
        "        k = kj[moving] - i[moving]\n",
        "        k = kj[moving] - i[moving] + 1\n",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: parked-at-goal branch disabled",
        "planner/fleet/sipp.py",
        "        if near_goal.size:",
        "        if False:",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: sum_lower_bound without departures",
        "planner/fleet/sipp.py",
        "        return sum(r.depart + s for r, s in zip(self.robots, self.solo))",
        "        return sum(s for r, s in zip(self.robots, self.solo))",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: lower_bound without departures",
        "planner/fleet/sipp.py",
        "        return max(r.depart + s for r, s in zip(self.robots, self.solo))",
        "        return max(s for r, s in zip(self.robots, self.solo))",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: moving reservations without the sampling margin",
        "planner/fleet/sipp.py",
        "        thresh = [self.sep + 0.5 * (f.v_max + v_top) * dt for f in fixed]",
        "        thresh = [self.sep for f in fixed]",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: waiting reservations without the sampling margin",
        "planner/fleet/sipp.py",
        "        park = [self.sep + 0.5 * f.v_max * dt for f in fixed]",
        "        park = [self.sep for f in fixed]",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: first_conflict without the sampling margin",
        "planner/fleet/sipp.py",
        "    bad = np.flatnonzero(d < separation + 0.5 * (a.v_max + b.v_max) * dt)",
        "    bad = np.flatnonzero(d < separation)",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: plan separation without the cells",
        "planner/fleet/sipp.py",
        "        return self.exec_separation(separation) + 3.0 * self.cell",
        "        return self.exec_separation(separation)",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: earliest departure ignored",
        "planner/fleet/sipp.py",
        "        k_dep0 = math.ceil(self.robot.depart / dt - 1e-9)",
        "        k_dep0 = 0",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: arrival before the goal is free for good",
        "planner/fleet/sipp.py",
        "                    good = good[good + n - 1 >= final_start]",
        "                    good = good",
        FLEET_PLAN_TESTS,
    ),
    _m(
        "fleet-plan: shared cells without the cell's reach",
        "planner/fleet/sipp.py",
        "    reach = plan.params.exec_separation(plan.separation) + c\n",
        "    reach = plan.params.exec_separation(plan.separation) - c\n",
        FLEET_PLAN_TESTS + FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-plan: a dependency keeps the nearest cell, not the furthest",
        "planner/fleet/sipp.py",
        "                        need_i[b] = max(need_i.get(b, 0.0), ei[a + 1])",
        "                        need_i[b] = min(need_i.get(b, math.inf), ei[a + 1])",
        FLEET_PLAN_TESTS + FLEET_SIM_TESTS,
    ),
    # --- sim/fleet.py: what the fleet run reports and the execution rule (issue 23)
    _m(
        "fleet-sim: min_separation over the first pair only",
        "sim/fleet.py",
        "            k_min = int(d.argmin())",
        "            k_min = 0",
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: min_clearance as the maximum",
        "sim/fleet.py",
        'r.min_clearance = min(r.min_clearance, float(np.nanmin(rows["clearance"])))',
        'r.min_clearance = min(r.min_clearance, float(np.nanmax(rows["clearance"])))',
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: max_tracking_error as the minimum",
        "sim/fleet.py",
        'r.max_track = max(r.max_track, float(np.nanmax(rows["cross_track_error"])))',
        'r.max_track = max(r.max_track, float(np.nanmin(rows["cross_track_error"])))',
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: one dependency dropped",
        "sim/fleet.py",
        "            for dep in dependencies(plan):",
        "            for dep in dependencies(plan)[1:]:",
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: delays ignored",
        "sim/fleet.py",
        "    hold = any(d.robot == r.name and d.t <= t < d.t + d.duration for d in delays)",
        "    hold = False",
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: a gate stopped at 1 u past it",
        "sim/fleet.py",
        "        room = limit - stop_margin - cmd.progress",
        "        room = limit + 1.0 - cmd.progress",
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: departure times ignored",
        "sim/fleet.py",
        "        if t < self.depart[i]:\n            return 0.0",
        "        if False:\n            return 0.0",
        FLEET_SIM_TESTS,
    ),
    _m(
        "fleet-sim: robot contacts not counted",
        "sim/fleet.py",
        "            r.robot_contacts += 1",
        "            r.robot_contacts += 0",
        FLEET_SIM_TESTS,
    ),
    # --- planner/profile.py: the exact drive profile
    _m(
        "profile: arcs not capped by the wheels",
        "planner/profile.py",
        "            cap = min(float(law.turn_limit(rho)), robot.speed_cap(rho), math.sqrt(CENTRIPETAL_SHARE * a_body * rho))",
        "            cap = min(float(law.turn_limit(rho)), math.sqrt(CENTRIPETAL_SHARE * a_body * rho))",
        PROFILE_TESTS,
    ),
    _m(
        "profile: lines not capped by the wheels",
        "planner/profile.py",
        "            out.append(SegmentLimit(min(law.straight, robot.speed_cap()), min(robot.accel_cap(), a_body)))",
        "            out.append(SegmentLimit(law.straight, min(robot.accel_cap(), a_body)))",
        PROFILE_TESTS,
    ),
    _m(
        "profile: no braking pass",
        "planner/profile.py",
        "        v_out[i] = v = min(v, lim.speed)",
        "        v_out[i] = v = lim.speed",
        PROFILE_TESTS,
    ),
    _m(
        "profile: forward pass without the acceleration bound",
        "planner/profile.py",
        "        v_in[i] = v = min(v, lim.speed)\n        v = min(math.sqrt(v * v + 2.0 * lim.accel * length), lim.speed)",
        "        v_in[i] = v = min(v, lim.speed)\n        v = lim.speed",
        PROFILE_TESTS,
    ),
    _m(
        "profile: a piece's time halved",
        "planner/profile.py",
        "            dt = 2.0 * (sb - sa) / (va + vb)",
        "            dt = (sb - sa) / (va + vb)",
        PROFILE_TESTS,
    ),
    _m(
        "profile: triangle peak at the middle",
        "planner/profile.py",
        "        cross = min(max(0.5 * length + (x2 - e2) / (2.0 * two_a), 0.0), length)",
        "        cross = min(max(0.5 * length, 0.0), length)",
        PROFILE_TESTS,
    ),
    _m(
        "profile: schedule lead ignored",
        "controllers/speed_profile.py",
        "    t = schedule.time_at(s) + params.schedule_lead",
        "    t = schedule.time_at(s)",
        CONTROLLER_TESTS,
    ),
    # --- arcpath/montecarlo.py: the seeds and the safety figures
    _m(
        "montecarlo: every run under the master seed",
        "arcpath/montecarlo.py",
        '            disturb={**base, "seed": s},',
        '            disturb={**base, "seed": seed},',
        MONTE_CARLO_TESTS,
    ),
    _m(
        "montecarlo: run seeds not from the master seed",
        "arcpath/montecarlo.py",
        "    state = np.random.SeedSequence(seed).generate_state(runs, dtype=np.uint32)",
        "    state = np.random.SeedSequence(0).generate_state(runs, dtype=np.uint32)",
        MONTE_CARLO_TESTS,
    ),
    _m(
        "montecarlo: worst clearance is the best",
        "arcpath/montecarlo.py",
        '            "worst": float(clear.min()) if clear.size else None,',
        '            "worst": float(clear.max()) if clear.size else None,',
        MONTE_CARLO_TESTS,
    ),
    _m(
        "montecarlo: p01 is the median",
        "arcpath/montecarlo.py",
        "np.percentile(clear, 1.0)",
        "np.percentile(clear, 50.0)",
        MONTE_CARLO_TESTS,
    ),
    _m(
        "montecarlo: runs that did not run left out of the clean fraction",
        "arcpath/montecarlo.py",
        '"clean": (sum(1 for r in ran if r["clean"]) / n) if n else 0.0,',
        '"clean": (sum(1 for r in ran if r["clean"]) / max(len(ran), 1)) if n else 0.0,',
        MONTE_CARLO_TESTS,
    ),
    _m(
        "montecarlo: rollover episodes counted, not runs",
        "arcpath/montecarlo.py",
        '"rollovers": sum(1 for r in ran if r["rollovers"]),',
        '"rollovers": sum(r["rollovers"] for r in ran),',
        MONTE_CARLO_TESTS,
    ),
    _m(
        "montecarlo: errors not counted",
        "arcpath/montecarlo.py",
        '"errors": n - len(ran),',
        '"errors": 0,',
        MONTE_CARLO_TESTS,
    ),
    # --- planner/scene_io.py: the scene loader's checks
    _m(
        "scene_io: empty x range accepted",
        "planner/scene_io.py",
        "    if b[0] >= b[2]:",
        "    if b[0] > b[2]:",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: coordinate limit on bounds dropped",
        "planner/scene_io.py",
        "    if max(abs(v) for v in b) > MAX_COORDINATE:",
        "    if False:",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: negative clearance accepted",
        "planner/scene_io.py",
        "    if clearance < 0:\n",
        "    if clearance < -1.0:\n",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: negative turn radius accepted",
        "planner/scene_io.py",
        "    if turn < 0:\n",
        "    if turn < -1.0:\n",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: zero meters_per_unit accepted",
        "planner/scene_io.py",
        "        if mpu <= 0:",
        "        if mpu < 0:",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: zero circle radius accepted",
        "planner/scene_io.py",
        '    if radius <= 0:\n        raise SceneError(source, f"{field}.radius"',
        '    if radius < 0:\n        raise SceneError(source, f"{field}.radius"',
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: duplicate obstacle names accepted",
        "planner/scene_io.py",
        '        if name in seen:\n            raise SceneError(source, name_field, f"duplicate obstacle name',
        '        if False:\n            raise SceneError(source, name_field, f"duplicate obstacle name',
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: route point bounds check on x only",
        "planner/scene_io.py",
        "        if not (xmin <= x <= xmax and ymin <= y <= ymax):",
        "        if not (xmin <= x <= xmax):",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: route point clearance tolerance x1e4",
        "planner/scene_io.py",
        "        limit = scene.clearance - CLEARANCE_TOL",
        "        limit = scene.clearance - 1e4 * CLEARANCE_TOL",
        SCENE_IO_TESTS,
    ),
    _m(
        "scene_io: a robot as wide as the clearance fits",
        "planner/scene_io.py",
        "    if not scene.clearance > r:",
        "    if not scene.clearance >= r:",
        SCENE_IO_TESTS,
    ),
    # --- sim/recording/
    _m(
        "recording: metrics/clearance + 5",
        "sim/recording/writer.py",
        "columns=_scalars(values, rows)",
        'columns=_scalars(values + 5.0 if key == "clearance" else values, rows)',
        RECORDING_TESTS,
    ),
    _m(
        "recording: speed series dropped",
        "sim/recording/writer.py",
        "            if key not in POSE_KEYS:",
        '            if key not in POSE_KEYS and key != "speed":',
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
        '("metrics/clearance_required", self._clearance),',
        '("metrics/clearance_required", self._clearance + 1.0),',
        RECORDING_TESTS,
    ),
    # --- sim/shift.py: a shift in physics (issue 26)
    _m(
        "shift-sim: dwell not kept",
        "sim/shift.py",
        "r.dwell_end = max(t + (rules.service if r.service[r.k] else 0.0), trip.dwell_until)",
        "r.dwell_end = max(t, trip.dwell_until - 0.05)",
        SHIFT_SIM_TESTS,
    ),
    _m(
        "shift-sim: breakdowns ignored",
        "sim/shift.py",
        "    broken = any(d.at <= t < d.at + d.duration for d in r.breaks)\n",
        "    broken = False\n",
        SHIFT_SIM_TESTS,
    ),
    _m(
        "shift-sim: 30 u of the others' cells not yet left skipped",
        "sim/shift.py",
        'lo = int(np.searchsorted(other.s1, progress[i], side="right"))',
        'lo = int(np.searchsorted(other.s1, progress[i] + 30.0, side="right"))',
        SHIFT_SIM_TESTS,
    ),
    _m(
        "shift-sim: candidates cut at the trip's first entry",
        "sim/shift.py",
        'hi = int(np.searchsorted(other.leave, t_hi, side="right"))',
        'hi = int(np.searchsorted(other.leave, float(tab.enter[group].min()), side="right"))',
        SHIFT_SIM_TESTS,
    ),
    _m(
        "shift-sim: picked at the arrival",
        "sim/shift.py",
        "done[key] = r.trip_times[k][2]",
        "done[key] = r.trip_times[k][1]",
        SHIFT_SIM_TESTS,
    ),
    _m(
        "shift-sim: throughput over the run's end",
        "sim/shift.py",
        "return 3600.0 * self.completed / self.makespan if self.makespan > 0 else 0.0",
        "return 3600.0 * self.completed / self.end if self.end > 0 else 0.0",
        SHIFT_SIM_TESTS,
    ),
    _m(
        "shift-recording: a picked task stays open",
        "sim/recording/shift.py",
        "            if name in open_now:\n                open_now.remove(name)\n",
        "            pass\n",
        ("tests/test_shift_recording.py",),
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


def stale_reason(m: Mutation) -> str | None:
    """Why ``m`` no longer applies (its file is gone, or its text does not occur exactly
    once), or None when it does."""
    path = REPO / m.file
    if not path.is_file():
        return f"{m.file} does not exist"
    count = path.read_text().count(m.old)
    return None if count == 1 else f"the text to mutate occurs {count} times in {m.file}"


def run_mutation(m: Mutation, timeout: float) -> tuple[str, float, str]:
    """Apply ``m`` to a fresh copy and run its tests: ("killed" | "survived" |
    "stale" | "timeout", seconds, the last line pytest printed)."""
    source = (REPO / m.file).read_text()
    why = stale_reason(m)
    if why is not None:
        return "stale", 0.0, why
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
    if not chosen:
        print(f"no mutation id contains {args.k!r}", file=sys.stderr)
        return 2
    if args.list:
        for m in chosen:
            print(f"{m.id}  [{m.file}]")
        return 0
    stale = [(m, why) for m in chosen if (why := stale_reason(m)) is not None]
    if stale:
        for m, why in stale:
            print(f"error: stale mutation {m.id!r}: {why}", file=sys.stderr)
        print(f"{len(stale)} stale mutation(s): update tools/mutate.py to the source; nothing was run", file=sys.stderr)
        return 2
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
