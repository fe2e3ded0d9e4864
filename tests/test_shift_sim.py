"""A shift driven in physics (sim.shift): trips in turn, dwells, breakdowns, the dependency rule
across trips, and the shift's JSON and exit code (arcpath.fleet.shift_json / run_shift).

The plans are built by hand (tests/shift_cases.py): every trip planned alone and chained."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from arcpath.fleet import run_shift, shift_json
from arcpath.planner.plan import Planner
from arcpath.sim.shift import cell_table, simulate_shift

from .shift_cases import DWELL, OPEN, SEPARATION, crossing, late_crosser, shift_plan, two_lanes

#: s: how far an executed pick or drop may be from the plan's (the controller's tick is 1/60 s,
#: the pursuit's arrival at rest within a few ticks of the profile's).
TRACK_S = 0.1


@pytest.fixture(scope="module")
def planner():
    return Planner(OPEN)


@pytest.fixture(scope="module")
def lanes(planner):
    plan = two_lanes(planner)
    return plan, simulate_shift(plan)


@pytest.fixture(scope="module")
def planned_break(planner):
    plan = crossing(planner, planned=True)
    return plan, simulate_shift(plan)


@pytest.fixture(scope="module")
def crosser(planner):
    plan = late_crosser(planner)
    return plan, simulate_shift(plan)


@pytest.fixture(scope="module")
def surprise(planner):
    plan = crossing(planner, planned=False)
    return plan, simulate_shift(plan)


def _still(r, t0: float, t1: float) -> tuple[float, float]:
    """(largest distance from its position at t0, largest speed) of robot result ``r`` over [t0, t1]:
    from its trace rows from the last one at or before t0 through the first one at or after t1 (the
    trace has no rows over a skip-ahead, when nothing moves)."""
    tr = r.trace
    i = max(int(np.searchsorted(tr["t"], t0, side="right")) - 1, 0)
    j = int(np.searchsorted(tr["t"], t1, side="left")) + 1
    assert j - i >= 2 and tr["t"][i] <= t0 and tr["t"][j - 1] >= t1
    x, y = tr["x"][i:j], tr["y"][i:j]
    return float(np.hypot(x - x[0], y - y[0]).max()), float(tr["speed"][i:j].max())


def test_picks_and_drops_follow_the_plan_in_order_and_time(lanes):
    plan, run = lanes
    assert run.clean and run.completed == 3 and not run.left_undone
    executed = sorted((t.picked, "picked", t.name) for t in run.tasks) + sorted(
        (t.dropped, "dropped", t.name) for t in run.tasks
    )
    planned = sorted((t.planned_picked, "picked", t.name) for t in run.tasks) + sorted(
        (t.planned_dropped, "dropped", t.name) for t in run.tasks
    )
    assert [e[1:] for e in sorted(executed)] == [p[1:] for p in sorted(planned)]
    # the plan's records are the trips' dwell ends
    for rec, t in zip(plan.tasks, run.tasks):
        assert (t.planned_picked, t.planned_dropped) == (rec.picked, rec.dropped)
        assert t.picked == pytest.approx(rec.picked, abs=TRACK_S)
        assert t.dropped == pytest.approx(rec.dropped, abs=TRACK_S)
    # a's last trip begins with a half turn on the spot at its last drop, then goes home
    a = run.robots[0]
    assert a.trips_done == a.trips == 5
    home = plan.trips[0][-1].trajectory
    assert a.trace["x"][-1] == pytest.approx(home.path.end[0], abs=0.1)
    assert a.trace["heading"][-1] == pytest.approx(math.pi, abs=0.05) or a.trace["heading"][-1] == pytest.approx(
        -math.pi, abs=0.05
    )
    assert run.robot_contacts == 0 and run.collisions == 0 and run.min_separation >= SEPARATION
    # the run ends when the last robot is home (not at the time limit after a skip-ahead)
    assert run.end == pytest.approx(max(r.trip_times[-1][2] for r in run.robots), abs=2 / 60)


def test_the_skip_ahead_changes_nothing_but_the_steps(lanes, planned_break):
    for plan, run in (lanes, planned_break):
        slow = simulate_shift(plan, skip_rest=False)
        assert slow.physics_steps > run.physics_steps
        for a, b in zip(run.tasks, slow.tasks):
            assert (a.picked, a.dropped) == pytest.approx((b.picked, b.dropped), abs=1e-9)
        assert run.end == pytest.approx(slow.end, abs=1e-9)


def test_a_robot_without_trips_stays_parked(planner):
    base = two_lanes(planner)
    plan = shift_plan(
        {**{r.name: r.point for r in base.robots}, "c": (20.0, 280.0)},
        {**{r.name: list(t) for r, t in zip(base.robots, base.trips)}, "c": []},
        {"t1": 0.0, "t2": 0.0, "t3": 3.0},
    )
    run = simulate_shift(plan)
    c = run.robots[2]
    assert run.completed == 3 and run.clean and c.trips == c.trips_done == 0 and c.busy == 0.0
    assert np.hypot(c.trace["x"] - 20.0, c.trace["y"] - 280.0).max() < 1e-6


def test_every_dwell_is_kept_standing_still(lanes):
    plan, run = lanes
    for r, trips in zip(run.robots, plan.trips):
        for (t0, arrive, leave), trip in zip(r.trip_times, trips):
            service = DWELL if trip.kind != "to_dock" else 0.0
            assert leave - arrive >= service - 1e-6
            assert leave >= trip.dwell_until - 1e-9
            assert t0 >= trip.trajectory.depart - 1e-9  # never sets out before the planned departure
            if service:
                moved, speed = _still(r, arrive + 0.1, leave)
                assert moved < 1e-3 and speed < 1e-3


def test_a_planned_breakdown_stands_still_and_nobody_touches(planned_break):
    plan, run = planned_break
    a = run.robots[0]
    (at, end) = a.breakdowns[0]
    v = 5.0
    brake = v / plan.scene.robot.wheel_max_accel  # s to stop from top speed at the wheels' limit
    moved, speed = _still(a, at + brake + 0.1, end)
    assert moved < 1e-3 and speed < 1e-3
    # it really was driving when it broke down, and stopped within the wheels' limits
    k = int(np.searchsorted(a.trace["t"], at))
    assert a.trace["speed"][k] > 4.0
    stop = a.trace["t"][(a.trace["t"] > at) & (a.trace["speed"] < 1e-3)][0]
    assert stop - at <= brake + 0.1
    assert run.completed == 2 and run.clean and run.robot_contacts == 0
    assert run.min_separation >= SEPARATION
    # a went on only after the repair; b crossed a's stand after a had left it
    assert a.trip_times[1][2] >= end - 1e-9
    assert [m.kind for m in a.milestones if m.kind in ("breakdown", "repaired")] == ["breakdown", "repaired"]


def test_an_unplanned_breakdown_makes_the_other_wait_without_deadlock(surprise):
    _, run = surprise
    a, b = run.robots
    end = a.breakdowns[0][1]
    assert run.completed == 2 and run.clean and run.robot_contacts == 0
    assert run.min_separation >= SEPARATION
    # b waited for a at its gate, standing while a stood short of the crossing
    tb = run.tasks[1]
    assert tb.dropped - tb.planned_dropped > 1.0
    moved, _ = _still(b, end - 1.0, end)
    assert moved < 1e-3
    # it stood clear of a: a robot's width and more from a's line until a had gone past
    b_y = b.trace["y"][(b.trace["t"] > end - 1.0) & (b.trace["t"] < end)]
    assert b_y.size and b_y.max() < 150.0 - SEPARATION


def test_a_robot_that_set_out_long_before_waits_for_one_broken_down_ahead(crosser):
    _, run = crosser
    a, b = run.robots
    _, end = b.breakdowns[0]
    assert run.completed == 2 and run.clean and run.robot_contacts == 0
    assert run.min_separation >= SEPARATION
    # a stood at its gate, clear of b's line, while b stood short of the crossing
    moved, _ = _still(a, end - 1.0, end)
    assert moved < 1e-3
    x = a.trace["x"][(a.trace["t"] > end - 1.0) & (a.trace["t"] < end)]
    assert x.size and x.max() < 200.0 - SEPARATION
    assert run.tasks[0].dropped - run.tasks[0].planned_dropped > 1.0


def test_without_the_rule_the_unplanned_breakdown_collides(surprise):
    plan, _ = surprise
    run = simulate_shift(plan, rule="none")
    assert run.robot_contacts >= 1 or run.min_separation < SEPARATION
    assert not run.clean


def test_a_plan_with_two_robots_in_one_place_at_once_is_refused(planner):
    plan = two_lanes(planner)
    # b's trips moved onto a's lane at a's times: the same cells at overlapping times
    a_trips = plan.trips[0]
    b_trips = tuple(
        dataclasses.replace(t, robot="b", trajectory=dataclasses.replace(t.trajectory, name="b")) for t in a_trips[:2]
    )
    bad = dataclasses.replace(plan, trips=(a_trips, b_trips))
    with pytest.raises(ValueError, match="not conflict-free"):
        simulate_shift(bad)


def test_shift_json_numbers_by_hand(lanes):
    plan, run = lanes
    out = shift_json(plan, run, None)
    json.dumps(out, allow_nan=False)
    for key in (
        "tasks",
        "completed",
        "throughput_per_hour",
        "flow_time",
        "replan_ms",
        "utilisation",
        "robot_contacts",
        "collisions",
        "min_separation",
        "separation",
        "lower_bound",
        "makespan",
    ):
        assert key in out
    assert [set(t) >= {"name", "robot", "release", "picked", "dropped"} for t in out["tasks"]] == [True] * 3
    dropped = [t["dropped"] for t in out["tasks"]]
    release = [t["release"] for t in out["tasks"]]
    makespan = max(dropped)
    assert out["makespan"] == pytest.approx(makespan)
    assert out["completed"] == 3
    assert out["throughput_per_hour"] == pytest.approx(3 / (makespan / 3600.0))
    flows = sorted(d - r for d, r in zip(dropped, release))
    assert out["flow_time"]["mean"] == pytest.approx(sum(flows) / 3)
    # p95 of three values, linear between order statistics: rank 0.95 * 2 = 1.9
    assert out["flow_time"]["p95"] == pytest.approx(flows[1] + 0.9 * (flows[2] - flows[1]))
    # plan_ms 12, 30, 7: p50 12, p99 at rank 1.98 between 12 and 30
    assert out["replan_ms"] == {"p50": pytest.approx(12.0), "p99": pytest.approx(12.0 + 0.98 * 18.0)}
    # a is on its tasks from 0 to t2's drop, b from its departure (4 s) to t3's drop, but for the
    # ticks between a dwell's end and the next trip's departure on the plan's 0.1 s grid (< 0.1 s each)
    a_busy = out["tasks"][1]["dropped"] - 0.0
    b_busy = out["tasks"][2]["dropped"] - 4.0
    assert out["utilisation"] <= (a_busy + b_busy) / (2 * makespan)
    assert out["utilisation"] == pytest.approx((a_busy + b_busy) / (2 * makespan), abs=5 * 0.1 / (2 * makespan))
    assert out["robot_contacts"] == 0 and out["collisions"] == 0 and out["min_separation"] >= SEPARATION
    assert out["separation"] == SEPARATION and out["left_undone"] == []


def test_run_shift_exits_4_naming_what_was_left_undone(planner):
    base = two_lanes(planner)
    done = run_shift(base)
    assert done.failure_reason() is None
    extra = dataclasses.replace(base, until=40.0)
    plan = shift_plan(
        {r.name: r.point for r in base.robots},
        {r.name: list(t) for r, t in zip(base.robots, base.trips)},
        {"t1": 0.0, "t2": 0.0, "t3": 3.0},
        until=extra.until,
        unassigned=["t9"],
    )
    run = run_shift(plan)
    reason = run.failure_reason()
    assert reason is not None and reason.startswith("run not clean: ")
    assert "3 of 4 tasks left undone at t=40.00 s" in reason
    assert "t2 (not picked, a)" in reason and "t3 (picked, not dropped, b)" in reason
    assert "t9 (never assigned)" in reason and "t1" not in reason.split("undone")[1]
    assert run.sim.end == pytest.approx(40.0, abs=1e-6)
    out = shift_json(plan, run.sim, None)
    json.dumps(out, allow_nan=False)  # what arcpath fleet --json prints
    assert out["completed"] == 1 and {t["name"] for t in out["left_undone"]} == {"t2", "t3", "t9"}


def _all_dependencies(plan, reach: float) -> list[tuple[int, float, int, float]]:
    """Every dependency of the occupancy rule, by brute force over all cell pairs of all trips of
    every two robots (no pruning): (robot j, enter S, robot i, left S) where j's cell is near i's
    and i's is planned to be left before j's is entered."""
    tables = [cell_table(trips, plan.params.cell) for trips in plan.trips]
    out = []
    for j, tj in enumerate(tables):
        for i, ti in enumerate(tables):
            if i == j:
                continue
            d = np.hypot(tj.mid[:, None, 0] - ti.mid[None, :, 0], tj.mid[:, None, 1] - ti.mid[None, :, 1])
            b, a = np.nonzero((d < reach) & (ti.leave[None, :] <= tj.enter[:, None]))
            out.extend(zip([j] * b.size, tj.s0[b].tolist(), [i] * b.size, ti.s1[a].tolist()))
    return out


@pytest.mark.parametrize("case", ["planned_break", "surprise", "crosser"])
def test_every_unpruned_dependency_is_kept_in_physics(case, request):
    """The lazy, pruned dependencies are sound: every dependency of the unpruned rule holds in the
    run's traces (no robot passes ``enter`` before the other has reached ``left``)."""
    plan, run = request.getfixturevalue(case)
    reach = plan.params.exec_separation(plan.separation) + plan.params.cell
    deps = _all_dependencies(plan, reach)
    assert len(deps) > 100
    tick = 1.0 / 60.0
    for j, enter, i, left in deps:
        tj, tr_i = run.robots[j].trace, run.robots[i].trace
        passed = tj["progress"] > enter + 1e-9
        if not passed.any():
            continue
        t_enter = tj["t"][np.argmax(passed)]
        reached = tr_i["progress"] >= left - 1e-9
        assert reached.any() and tr_i["t"][np.argmax(reached)] <= t_enter + tick


def test_the_bench_shift_runs_clean():
    """bench/shift_sim.py's synthetic shift (a few robots, a minute): every task done, no contact."""
    import sys

    from .common import REPO

    sys.path.insert(0, str(REPO / "bench"))
    from shift_sim import lanes_shift

    plan = lanes_shift(4, 70.0)
    run = simulate_shift(plan, trace_stride=6, parked_stride=60)
    assert len(plan.tasks) >= 4 and run.completed == len(plan.tasks) and run.clean


def test_trips_of_no_length_are_arrived_at_once(planner, lanes):
    """A trip that starts where it ends (first or last) is arrived at its departure: the other
    trips and the tasks' times are those of the run without them."""
    from arcpath.planner.fleet import PlannedLeg, Trajectory
    from arcpath.planner.fleet.tasks import Trip
    from arcpath.planner.geometry import Line, Path

    base, run0 = lanes
    b_trips = list(base.trips[1])

    def stay(point, depart, until):
        timing = b_trips[0].trajectory.legs[0].timing
        path = Path((Line(point, point),))
        leg = PlannedLeg(
            0.0,
            0.0,
            depart,
            dataclasses.replace(timing, t=timing.t[:1], s=timing.s[:1], v=timing.v[:1], a=timing.a[:0]),
        )
        return Trip("b", "to_dock", None, Trajectory("b", path, (leg,)), until)

    end = b_trips[-1]
    trips = [stay((20.0, 200.0), 0.0, 1.0), *b_trips, stay(end.trajectory.path.end, end.dwell_until, end.dwell_until)]
    plan = dataclasses.replace(base, trips=(base.trips[0], tuple(trips)))
    run = simulate_shift(plan)
    b = run.robots[1]
    assert run.clean and run.completed == 3 and b.trips_done == b.trips == len(trips)
    for t, t0 in zip(run.tasks, run0.tasks):
        assert (t.picked, t.dropped) == pytest.approx((t0.picked, t0.dropped), abs=1e-9)
    assert b.trip_times[0] == pytest.approx((0.0, 0.0, 1.0 + 1 / 60), abs=1 / 60)
