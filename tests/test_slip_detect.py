"""The controller's slip detection (controllers.pursuit.measured_slip, PursuitParams.slip_allowance).

* ``measured_slip`` is the difference of the two wheels' ratios of ground
  speed to command, against hand-made wheel speeds (closed form).
* The controller switches to its slip allowance only after two steady ticks
  that show more than ``slip_detect`` of differential slip: never for wheels
  that do what they are told, nor while they are still slewing.
* In the physics: the default controller, which detects slip, takes a
  radius-10 turn cleanly under 5 % slip where a controller that trusts its
  wheels rolls over; without slip the two drive exactly the same run.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from arcpath.controllers import Pose, PurePursuitController, PursuitParams, wheel_speeds
from arcpath.controllers.pursuit import measured_slip
from arcpath.controllers.speed_profile import SlipAwareLaw
from arcpath.planner.profile import drive_profile
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import Scene
from arcpath.planner.speed import SpeedLaw
from arcpath.sim import Disturbance, simulate
from arcpath.sim.run import expected_slip
from arcpath.sim.types import END_GOAL, END_ROLLOVER

from .common import build_path

LAW = SpeedLaw()
EMPTY = Scene("empty", (-1000.0, -1000.0, 1000.0, 1000.0), 10.0, 10.0)
TRUSTING = PursuitParams(slip_allowance=0.0)


def _one_arc():
    return build_path((0.0, 0.0), 0.0, [("line", 60.0), ("arc", 10.0, math.pi / 2), ("line", 40.0)])


# --------------------------------------------------------------------------- measured_slip


@pytest.mark.parametrize(
    ("loss_left", "loss_right"), [(0.0, 0.0), (0.03, 0.0), (0.0, 0.05), (0.02, 0.02), (0.01, 0.04)]
)
def test_measured_slip_is_the_difference_of_the_wheels_ratios(loss_left, loss_right):
    b = 4.0
    cmd = wheel_speeds(2.5, 2.5 / 10.0, b, 100.0)  # a left turn of radius 10
    ground = (cmd[0] * (1.0 - loss_left), cmd[1] * (1.0 - loss_right))
    v = 0.5 * (ground[0] + ground[1])
    omega = (ground[1] - ground[0]) / b
    assert measured_slip(cmd, v, omega, b, 0.2) == pytest.approx(abs(loss_left - loss_right), abs=1e-12)


def test_measured_slip_ignores_a_command_scaled_as_a_whole_and_slow_wheels():
    cmd = (2.0, 3.0)
    assert measured_slip(cmd, 0.5 * 2.5, 0.5 * 0.25, 4.0, 0.2) == pytest.approx(0.0, abs=1e-12)  # half of it
    assert measured_slip((0.1, 3.0), 1.0, 0.5, 4.0, 0.2) is None  # a wheel slower than the least


# --------------------------------------------------------------------------- the controller


def _cruise(ctrl: PurePursuitController, ticks: int, loss_left: float, v_start: float = 0.0) -> list[bool]:
    """Drive a toy plant with ``ctrl`` for ``ticks`` ticks at 60 Hz: wheels
    (from rest, or from ``v_start`` u/s) that slew toward each command at
    ``wheel_accel`` (4 steps a tick), the left one losing ``loss_left`` of its
    speed, the robot held at the path's start. The detection flag after each tick."""
    p = ctrl.params
    b, dt = p.track_width, 1.0 / 240.0
    wheels = [v_start, v_start]
    target = [v_start, v_start]
    seen = []
    for k in range(ticks):
        ground = (wheels[0] * (1.0 - loss_left), wheels[1])
        v_meas, w_meas = 0.5 * (ground[0] + ground[1]), (ground[1] - ground[0]) / b
        cmd = ctrl.command(Pose(0.0, 0.0, 0.0), v_meas, k / 60.0, w_meas)
        target = [cmd.v - 0.5 * cmd.omega * b, cmd.v + 0.5 * cmd.omega * b]
        for _ in range(4):
            for i in (0, 1):
                step = min(max(target[i] - wheels[i], -p.wheel_accel * dt), p.wheel_accel * dt)
                wheels[i] += step
        seen.append(ctrl.slip_detected)
    return seen


def _line_controller() -> PurePursuitController:
    path = build_path((0.0, 0.0), 0.0, [("line", 200.0), ("arc", 10.0, math.pi / 2), ("line", 50.0)])
    return PurePursuitController(path, LAW, PursuitParams())


def test_wheels_that_do_what_they_are_told_are_never_taken_for_slip():
    ctrl = _line_controller()
    assert _cruise(ctrl, 40, 0.0) == [False] * 40
    assert ctrl.slip_detected_at is None


def test_slip_is_detected_once_the_wheels_have_reached_the_command_and_switches_the_turn_limits():
    ctrl = _line_controller()
    plain_arc_limit = float(ctrl.profile.arc_limit[0])
    seen = _cruise(ctrl, 40, 0.02)
    # 5 u/s from rest at 20 u/s^2 takes 0.25 s (15 ticks): no check while the wheels slew
    first = seen.index(True)
    assert 15 <= first <= 17 and all(seen[first:])
    assert ctrl.slip_detected_at == pytest.approx(first / 60.0)
    assert isinstance(ctrl.speed_law, SlipAwareLaw) and ctrl.speed_law.slip == 0.05
    # the arc's limit is now the turn limit at the radius 5 % slip may make (0.5638 u/s)
    assert float(ctrl.profile.arc_limit[0]) == pytest.approx(0.5638 * (1 - ctrl.params.speed_margin), abs=1e-4)
    assert plain_arc_limit == pytest.approx(2.5 * (1 - ctrl.params.speed_margin))


def test_slip_below_the_threshold_or_with_detection_off_is_not_detected():
    assert _cruise(_line_controller(), 40, 0.004) == [False] * 40  # under slip_detect (0.005)
    off = PurePursuitController(_line_controller().path, LAW, TRUSTING)
    assert _cruise(off, 40, 0.05) == [False] * 40  # slip_allowance 0: detection off


def test_a_command_the_wheels_are_still_slewing_to_is_not_checked():
    """The wheels lag a big step of the command: measured against the command
    they would look like slip; the controller waits until they must have reached it."""
    ctrl = _line_controller()
    ctrl.command(Pose(0.0, 0.0, 0.0), 0.0, 0.0, 0.0)  # from rest: commands 5 u/s
    # the wheels slew 1/3 u/s a tick: they reach 5 u/s in the 15th tick, not half a tick early
    for k in range(1, 16):
        v = min(5.0, k * ctrl.params.wheel_accel / 60.0)
        ctrl.command(Pose(0.0, 0.0, 0.0), 0.9 * v, k / 60.0, 0.1)  # lopsided and short: not yet judged
        assert not ctrl.slip_detected, k
    ctrl.command(Pose(0.0, 0.0, 0.0), 4.5, 16 / 60.0, 0.1)  # reached by now: a lopsided 4.5 is slip
    assert ctrl.slip_detected and ctrl.slip_detected_at == pytest.approx(16 / 60.0)


def test_without_a_yaw_rate_nothing_is_detected():
    ctrl = _line_controller()
    for k in range(10):
        ctrl.command(Pose(0.0, 0.0, 0.0), 3.0, k / 60.0)
    assert not ctrl.slip_detected


# --------------------------------------------------------------------------- the schedule judged against


def test_expected_slip():
    d = Disturbance(slip=0.03, seed=1)
    assert expected_slip(PursuitParams(), None) == 0.0
    assert expected_slip(PursuitParams(), Disturbance(pose_sigma=0.05)) == 0.0
    assert expected_slip(PursuitParams(), d) == 0.05  # the allowance the controller will switch to
    assert expected_slip(PursuitParams(), Disturbance(slip=0.2)) == 0.2
    assert expected_slip(TRUSTING, d) == 0.03
    assert expected_slip(PursuitParams(slip_margin=0.1), None) == 0.1
    assert expected_slip(PursuitParams(limit_turn_speed=False), d) == 0.0


# --------------------------------------------------------------------------- in the physics


def test_the_default_controller_takes_a_tight_turn_under_slip_where_a_trusting_one_rolls_over():
    d = Disturbance(slip=0.05, seed=4)
    trusting = simulate(EMPTY, _one_arc(), pursuit=TRUSTING, disturbance=d)
    default = simulate(EMPTY, _one_arc(), disturbance=d)
    assert trusting.end_reason == END_ROLLOVER
    assert default.end_reason == END_GOAL and default.clean
    # judged against the slip-aware schedule, which it keeps ahead of
    slow = drive_profile(_one_arc(), SlipAwareLaw(LAW, 0.05, 4.0, 0.05, 0.95), RobotParams())  # type: ignore[arg-type]
    assert default.drive_time == pytest.approx(slow.time)
    assert default.planned_time < default.time < default.drive_time


def test_without_slip_the_default_controller_drives_the_trusting_ones_run():
    for d in (None, Disturbance(pose_sigma=0.05, heading_sigma=math.radians(0.5), seed=3)):
        a = simulate(EMPTY, _one_arc(), disturbance=d)
        b = simulate(EMPTY, _one_arc(), pursuit=TRUSTING, disturbance=d)
        assert a.clean and b.clean
        assert (a.time, a.steps, a.drive_time) == (b.time, b.steps, b.drive_time)
        assert a.trace.x.tolist() == b.trace.x.tolist()


def test_params_check_the_new_fields():
    for name, bad in (("slip_allowance", 0.6), ("slip_detect", 0.0), ("wheel_accel", -1.0)):
        with pytest.raises(ValueError, match=f"PursuitParams.{name} must be"):
            dataclasses.replace(PursuitParams(), **{name: bad})


def test_the_cli_flag_sets_the_allowance():
    from arcpath.cli import build_parser
    from arcpath.commands.simulate import sim_options

    parser = build_parser()
    _, default = sim_options(parser.parse_args(["simulate", "--route", "O", "A"]))
    _, off = sim_options(parser.parse_args(["simulate", "--route", "O", "A", "--slip-allowance", "0"]))
    assert (default.slip_allowance, off.slip_allowance) == (0.05, 0.0)
    with pytest.raises(SystemExit):
        parser.parse_args(["simulate", "--route", "O", "A", "--slip-allowance", "0.5"])


def test_a_command_cut_outside_the_controller_is_not_taken_for_slip():
    """A protective hold zeroes the command on an arc: the wheels go straight
    where the controller asked them to turn. Told what was applied
    (``applied``), the controller sees no slip; judged against its own command
    (what it did before, which made a robot yielding to a walker on the seed
    floor's radius-10 turn crawl at the slip law's 0.56 u/s and stall) it does."""
    seen = {}
    for told in (True, False):
        path = build_path((0.0, 0.0), 0.0, [("arc", 10.0, math.pi / 2), ("line", 50.0)])
        ctrl = PurePursuitController(path, LAW, PursuitParams())
        arc = Pose(0.0, 0.0, 0.0)  # at the arc's start: the controller turns
        for k in range(30):
            cmd = ctrl.command(arc, 1.0, k / 60.0, 0.0)  # held: braking at 1 u/s, not turning
            assert abs(cmd.omega) > 0.0
            if told:
                ctrl.applied(0.0, 0.0)
        seen[told] = ctrl.slip_detected
    assert seen == {True: False, False: True}
