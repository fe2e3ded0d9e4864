"""The fleet planner's reservations against brute force, at the planner's own threshold.

``plan_fleet`` promises trajectories whose centres stay ``plan_separation``
apart at every instant (the user's separation plus the execution margins).
Its search gets there by *certified sampling*: at every sample ``k dt`` two
robots must be ``plan_separation + (v_a + v_b) dt / 2`` apart, the margin
covering what they can close in between. These tests check both, on the
returned trajectories only (``Trajectory.points``, closed form), with no use
of the planner's internals:

* at every sample ``k dt`` of the plan's grid, the distance is at least
  ``plan_separation + (|v_a| + |v_b|) dt / 2`` with the robots' actual speeds
  there (a weaker bound than the planner's, which uses their top speeds);
* on a grid 20 times finer, the distance is at least ``plan_separation``.

A reservation timed one step late passes the user's separation (the margins
hide it) but not the first check; a robot parked at its goal forgotten by the
search fails both. ``sum_lower_bound`` and ``lower_bound`` are checked where a
plan attains them: robots that never meet.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.fleet import FleetNoPlanError, FleetParams, FleetPlan, FleetRobot, plan_fleet
from arcpath.planner.scene import Scene

OPEN = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
SEPARATION = 6.0


def _speeds(traj, t: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """|ds/dt| (u/s) along the trajectory at times ``t`` (s), by a central difference of its
    closed-form progress (one-sided at 0)."""
    lo = np.maximum(t - h, 0.0)
    return np.abs(traj.progress(t + h) - traj.progress(lo)) / (t + h - lo)


def sample_margin(plan: FleetPlan) -> tuple[float, str]:
    """Least ``d - (plan_separation + (|v_a| + |v_b|) dt / 2)`` (u) over every pair of robots
    and every sample ``k dt`` from 0 until all are parked, and where it is."""
    dt = plan.params.dt
    need = plan.params.plan_separation(plan.separation)
    n = math.ceil(max(t.arrive for t in plan.trajectories) / dt) + 3
    ts = np.arange(n) * dt
    pos = [t.points(ts) for t in plan.trajectories]
    vel = [_speeds(t, ts) for t in plan.trajectories]
    best, where = math.inf, ""
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            d = np.hypot(*(pos[i] - pos[j]).T) - need - 0.5 * dt * (vel[i] + vel[j])
            k = int(np.argmin(d))
            if d[k] < best:
                best = float(d[k])
                where = f"{plan.trajectories[i].name}-{plan.trajectories[j].name} at t={ts[k]:.2f} s"
    return best, where


def dense_min_distance(plan: FleetPlan, fine: int = 20) -> float:
    """Least centre distance (u) of any two robots on a grid ``fine`` times finer than the plan's."""
    step = plan.params.dt / fine
    ts = np.arange(0.0, max(t.arrive for t in plan.trajectories) + 1.0, step)
    pos = [t.points(ts) for t in plan.trajectories]
    return min(float(np.hypot(*(pos[i] - pos[j]).T).min()) for i in range(len(pos)) for j in range(i + 1, len(pos)))


def _assert_reservations_hold(plan: FleetPlan, label: str) -> None:
    need = plan.params.plan_separation(plan.separation)
    margin, where = sample_margin(plan)
    assert margin >= -1e-9, f"{label}: {-margin:.3f} u inside the certified threshold, {where}"
    dense = dense_min_distance(plan)
    assert dense >= need - 1e-9, f"{label}: centres {dense:.3f} u apart, plan separation {need:.3f} u"


def _cross(depart_b: float, angle: float = math.pi / 2) -> list[FleetRobot]:
    """Two 180 u straight routes crossing at (150, 150) at ``angle`` (rad); ``b`` leaves at ``depart_b`` (s)."""
    c, s = math.cos(angle), math.sin(angle)
    return [
        FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
        FleetRobot(
            "b", ("s", "n"), ((150.0 - 90.0 * c, 150.0 - 90.0 * s), (150.0 + 90.0 * c, 150.0 + 90.0 * s)), depart_b
        ),
    ]


@pytest.mark.parametrize("angle_deg", [90, 60])
def test_crossings_keep_the_certified_threshold_at_every_sample(angle_deg):
    # b's departure swept over 4 s in steps of the grid: a then passes well ahead of b, just
    # ahead, or waits for it; the boundary cases are where a reservation one step off shows.
    for k in range(40):
        depart = 0.1 * k
        plan = plan_fleet(OPEN, _cross(depart, math.radians(angle_deg)), SEPARATION, params=FleetParams(alternatives=0))
        _assert_reservations_hold(plan, f"b departs at {depart:.1f} s")


def _star(seed: int, n: int) -> list[FleetRobot]:
    """``n`` robots on 180 u diameters of a circle near the floor's centre, random angles and departures."""
    rng = np.random.default_rng(seed)
    robots = []
    for k in range(n):
        a = rng.uniform(0.0, 2.0 * math.pi)
        c = np.array([150.0, 150.0]) + rng.uniform(-15.0, 15.0, 2)
        u = 90.0 * np.array([math.cos(a), math.sin(a)])
        p0, p1 = (float(c[0] + u[0]), float(c[1] + u[1])), (float(c[0] - u[0]), float(c[1] - u[1]))
        robots.append(FleetRobot(f"r{k}", ("s", "g"), (p0, p1), float(rng.uniform(0.0, 5.0))))
    return robots


@pytest.mark.parametrize("wait_step", [0.1, 0.5])
def test_random_stars_of_three_and_four_keep_the_threshold(wait_step):
    planned = 0
    for seed in range(8):
        for n in (3, 4):
            try:
                plan = plan_fleet(
                    OPEN, _star(seed, n), SEPARATION, params=FleetParams(alternatives=0, wait_step=wait_step)
                )
            except FleetNoPlanError:
                continue  # prioritised planning may give up; what it returns must hold
            planned += 1
            _assert_reservations_hold(plan, f"seed {seed}, {n} robots")
    assert planned >= 10  # most of them plan: the check is not vacuous


def test_a_robot_parked_at_its_goal_blocks_the_path_of_those_planned_after_it():
    # p's route (120, 153) -> (160, 153) lies 3 u beside q's (40, 150) -> (260, 150). With q planned
    # first, p cannot leave its start before q passes it and reach its goal after q passed that,
    # so p fails and is planned first: then it is parked at (160, 153), on q's way, from 8 s on for
    # ever, and q (no alternative paths) cannot get by. Any plan returned must keep the separation.
    robots = [
        FleetRobot("q", ("w", "e"), ((40.0, 150.0), (260.0, 150.0))),
        FleetRobot("p", ("s", "g"), ((120.0, 153.0), (160.0, 153.0))),
    ]
    try:
        plan = plan_fleet(OPEN, robots, SEPARATION, params=FleetParams(alternatives=0, restarts=1))
    except FleetNoPlanError as err:
        assert set(err.robots) == {"p", "q"}
        return
    _assert_reservations_hold(plan, "q passing p's goal")


def test_the_threshold_check_fails_on_a_plan_that_breaks_it():
    # The witness itself: the same crossing with b's trajectory shifted 0.3 s later than planned
    # (a reservation that was off in time) comes out inside the threshold.
    from dataclasses import replace

    plan = plan_fleet(OPEN, _cross(2.1), SEPARATION, params=FleetParams(alternatives=0))
    assert sample_margin(plan)[0] >= 0.0
    worst = math.inf
    for shift in np.arange(-2.0, 2.01, 0.1):
        trajs = tuple(
            replace(t, legs=tuple(replace(leg, depart=leg.depart + shift) for leg in t.legs)) if t.name == "b" else t
            for t in plan.trajectories
        )
        worst = min(worst, sample_margin(replace(plan, trajectories=trajs))[0])
    assert worst < -1.0


def _far_apart(departs: tuple[float, ...]) -> list[FleetRobot]:
    """Robots on parallel 100 u routes 40 u apart: they never come near each other."""
    return [
        FleetRobot(f"r{k}", ("s", "g"), ((50.0, 40.0 + 40.0 * k), (150.0 + 10.0 * k, 40.0 + 40.0 * k)), d)
        for k, d in enumerate(departs)
    ]


def test_the_lower_bounds_count_departures_and_are_met_by_robots_that_never_meet():
    departs = (0.0, 2.5, 7.0, 12.0)
    plan = plan_fleet(OPEN, _far_apart(departs), SEPARATION)
    assert all(not t.waits for t in plan.trajectories)
    # Nobody waits, so the plan is the bound: each robot arrives at its departure + its solo time.
    assert plan.sum_of_times == pytest.approx(plan.sum_lower_bound, abs=1e-9)
    assert plan.makespan == pytest.approx(plan.lower_bound, abs=1e-9)
    # and each robot alone (a one-robot fleet) arrives when it does here
    alone = [plan_fleet(OPEN, [r], SEPARATION).makespan for r in _far_apart(departs)]
    assert plan.sum_lower_bound == pytest.approx(sum(alone), abs=1e-9)
    assert plan.lower_bound == pytest.approx(max(alone), abs=1e-9)
    # the departures are in the bound: it is more than the solo times alone by their sum
    solo_sum = sum(a - d for a, d in zip(alone, departs))
    assert plan.sum_lower_bound - solo_sum == pytest.approx(sum(departs), abs=1e-9)


def test_the_lower_bounds_hold_for_robots_that_wait():
    plan = plan_fleet(OPEN, _cross(1.0), SEPARATION, params=FleetParams(alternatives=0))
    assert any(t.waits for t in plan.trajectories)  # someone gave way
    assert plan.sum_lower_bound <= plan.sum_of_times + 1e-9
    assert plan.lower_bound <= plan.makespan + 1e-9
    alone = [plan_fleet(OPEN, [r], SEPARATION).makespan for r in _cross(1.0)]
    assert plan.sum_lower_bound == pytest.approx(sum(alone), abs=1e-9)


def test_a_robot_waiting_beside_a_passing_one_keeps_the_threshold():
    # b's start is just outside the plan separation from a's route, but inside it plus the sampling
    # margin of a passing robot: b may not wait there while a passes. Departing at 14.5-16 s it
    # would have to (it crosses a's route right after a), so the plan sends b first or ahead.
    need = FleetParams().plan_separation(SEPARATION)
    off = need + 0.15  # < need + 0.5 * dt * 5 u/s
    for depart in (14.5, 15.0, 16.0):
        robots = [
            FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
            FleetRobot("b", ("n", "s"), ((150.0, 150.0 + off), (150.0, 60.0)), depart),
        ]
        plan = plan_fleet(OPEN, robots, SEPARATION, params=FleetParams(alternatives=0))
        _assert_reservations_hold(plan, f"b departs at {depart:g} s")


def test_a_robot_whose_goal_is_on_a_later_path_arrives_after_it_is_passed():
    # b's goal is 4 u beside a's route; alone it would be there at 17.5 s, before a passes at about
    # 28 s, and then parked in a's way for ever: it must wait and arrive after a has gone by.
    robots = [
        FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
        FleetRobot("b", ("n", "g"), ((200.0, 240.0), (200.0, 154.0))),
    ]
    plan = plan_fleet(OPEN, robots, SEPARATION, params=FleetParams(alternatives=0))
    a, b = plan.trajectories
    assert b.waits
    assert float(a.progress(np.array([b.arrive]))[0]) > 200.0 - 60.0  # a is past b's goal (x = 200) by then
    _assert_reservations_hold(plan, "b parked beside a's route")


def _covered(deps, robot: str, after: str, s_enter: np.ndarray, s_left: np.ndarray) -> np.ndarray:
    """Whether each requirement "``robot`` may not pass ``s_enter`` before ``after`` has reached
    ``s_left``" is implied by one of ``deps`` (one with ``enter <= s_enter`` and ``left >= s_left``)."""
    mine = sorted((d.enter, d.left) for d in deps if d.robot == robot and d.after == after)
    if not mine:
        return np.zeros(s_enter.shape, dtype=bool)
    enters = np.array([e for e, _ in mine])
    best_left = np.maximum.accumulate(np.array([lf for _, lf in mine]))
    k = np.searchsorted(enters, s_enter + 1e-9, side="right") - 1
    return (k >= 0) & (best_left[np.maximum(k, 0)] >= s_left - 1e-9)


def _assert_dependencies_cover_every_shared_cell(plan: FleetPlan) -> int:
    """Brute force over every pair of cells of every two robots (the rule of
    :func:`planner.fleet.dependencies`, recomputed): cells whose midpoints are closer than
    ``exec_separation + cell`` are used in the plan's order, and a dependency says so."""
    from arcpath.planner.fleet import dependencies, path_points

    deps = dependencies(plan)
    c = plan.params.cell
    reach = plan.params.exec_separation(plan.separation) + c
    cells = []
    for t in plan.trajectories:
        edges = np.linspace(0.0, t.path.length, max(1, math.ceil(t.path.length / c)) + 1)
        mids = path_points(t.path, 0.5 * (edges[:-1] + edges[1:]))
        times = t.time_at(edges)
        enter, leave = times[:-1].copy(), times[1:].copy()
        enter[0], leave[-1] = -math.inf, math.inf  # parked at the start before, at the goal after
        cells.append((t.name, edges, mids, enter, leave))
    shared = 0
    for i in range(len(cells)):
        for j in range(i + 1, len(cells)):
            (na, ea, ma, ena, lva), (nb, eb, mb, enb, lvb) = cells[i], cells[j]
            d = np.hypot(ma[:, None, 0] - mb[None, :, 0], ma[:, None, 1] - mb[None, :, 1])
            a, b = np.nonzero(d < reach)
            shared += a.size
            first_a = lva[a] <= enb[b]
            first_b = lvb[b] <= ena[a]
            assert np.all(first_a | first_b), f"{na} and {nb} share a stretch at the same time"
            ok_b = _covered(deps, nb, na, eb[b[first_a]], ea[a[first_a] + 1])
            ok_a = _covered(deps, na, nb, ea[a[first_b & ~first_a]], eb[b[first_b & ~first_a] + 1])
            assert ok_b.all() and ok_a.all(), f"{na}/{nb}: {(~ok_b).sum() + (~ok_a).sum()} shared cells unordered"
    return shared


def test_the_dependencies_order_every_pair_of_cells_within_reach():
    shared = 0
    for depart in (0.0, 1.0, 2.5):
        shared += _assert_dependencies_cover_every_shared_cell(
            plan_fleet(OPEN, _cross(depart), SEPARATION, params=FleetParams(alternatives=0))
        )
    for seed in (0, 2, 4):
        shared += _assert_dependencies_cover_every_shared_cell(
            plan_fleet(OPEN, _star(seed, 3), SEPARATION, params=FleetParams(alternatives=0))
        )
    assert shared > 1000  # the crossings do share cells
