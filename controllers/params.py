"""Parameters of the path-tracking controller."""

from __future__ import annotations

import math
from dataclasses import dataclass

from arcpath.planner.params import check_range

__all__ = ["MAX_SLIP_MARGIN", "PursuitParams"]

#: Most wheel slip (fraction) the turn-speed limits can allow for
#: (``slip_margin`` and ``slip_allowance``): a run whose wheels may slip more
#: is refused up front (:func:`sim.run.expected_slip`), not driven.
MAX_SLIP_MARGIN = 0.5


def _check(name: str, value: float, lo: float, hi: float = math.inf, *, lo_open: bool = False) -> None:
    check_range("PursuitParams", name, value, lo, hi, lo_open=lo_open)


@dataclass(frozen=True, slots=True)
class PursuitParams:
    """Tuning of :class:`controllers.pursuit.PurePursuitController`.

    Attributes
    ----------
    lookahead_gain : s
        Lookahead distance per unit speed: ``L = clamp(k * v, L_min, L_max)``.
    lookahead_min, lookahead_max : u
        Bounds of the lookahead distance (arc length along the path).
    speed_margin : fraction in [0, 0.5)
        Arcs of the path are driven at ``v(rho) * (1 - speed_margin)``.
    radius_margin : fraction in [0, 0.5)
        The commanded curvature ``kappa`` caps the speed at
        ``v(1 / (|kappa| * (1 + radius_margin)))``: the turn limit of a
        slightly tighter turn than the one commanded. Negligible on straights
        and wide arcs, where ``v(rho)`` is flat.
    max_decel : u/s^2
        Deceleration the speed profile plans with before each arc.
    goal_decel : u/s^2
        Deceleration of the final approach (stop at the path's end).
    creep_speed : u/s
        Least speed of the final approach, so the goal is reached in finite time.
    goal_tolerance : u
        The goal is reached when the robot is this close to the path's end
        (and its progress is within this of the path's length).
    preview_time : s
        The feed-forward curvature is centred this far ahead (``s + v * t``)
        to make up for the command's hold between controller ticks.
    ramp_time : s
        The feed-forward curvature is the path's mean curvature over
        ``v * ramp_time`` (u) of arc length, and at least over the plan's
        joint window there (:attr:`planner.profile.DriveProfile.joints`:
        the stretch the robot's wheels and angular drive need for the step
        at the schedule's speed): a step in curvature (a line meeting an
        arc, an S-bend) becomes a ramp the rate-limited wheels can follow,
        centred on the joint. Three controller ticks: a shorter ramp could
        not be commanded, a longer one leaves the robot farther inside the
        turn (``|dkappa| (v ramp_time)^2 / 24``), and on the steep part of
        the speed law every correction back costs speed.
    max_curvature : 1/u
        The curvature command is clamped to +-this (and to at least the
        feed-forward's magnitude). It bounds how much a correction can slow
        the robot through the turn-speed limit, so a transient heading error
        cannot brake it to a standstill.
    progress_window : u
        The progress is searched within this arc length either side of the
        previous progress (keeps it from jumping across a U-turn).
    schedule_lead : s
        With a speed schedule (the plan's drive profile), the speed commanded
        at progress ``s`` is the schedule's speed this long after the
        schedule passes ``s``: one controller period, so that wheels slewing
        at their top rate reach it when the next command comes.
    schedule_lag : s
        The schedule is read at the progress the robot will have this much
        later (``s + v * schedule_lag``): the drive's delay. In ``sim`` the
        body moves with the velocity solved in the step before, which leaves
        it half a physics step (1/480 s) behind wheels whose speed ramps
        linearly; uncorrected, the robot would run that far behind its
        schedule and brake past the end.
    stop_speed : u/s
        With a speed schedule the goal counts as reached only once the robot,
        within ``goal_tolerance`` of the end, is slower than this: it has come
        to rest where the schedule stops it.
    limit_turn_speed : bool
        False disables every turn-speed limit (the arcs' and the commanded
        curvature's): the robot drives ``v0`` through turns. For tests that
        show the rollover monitor firing.
    slip_margin : fraction in [0, MAX_SLIP_MARGIN]
        Wheel slip the turn-speed limits allow for: a turn of radius ``rho``
        is driven no faster than ``v(rho_slip)``, ``rho_slip`` the radius the
        robot drives when its inner wheel loses this fraction of its speed
        (:func:`controllers.speed_profile.slip_radius`). 0 (the default)
        trusts the wheels (until it measures slip: ``slip_allowance``).
    slip_allowance : fraction in [0, MAX_SLIP_MARGIN]
        Wheel slip the turn-speed limits allow for once the controller has
        *measured* slip: from the first control tick at which the wheels'
        ground speeds (from the measured forward speed and yaw rate) differ
        from the speeds it commanded by more than ``slip_detect``
        (differentially), it drives as with ``slip_margin = slip_allowance``
        for the rest of the run (with ``slip_margin`` > 0 it allows for that
        from the start and does not watch). A robot
        whose wheels do what they are told is never slowed. 0 turns the
        detection off (the controller then trusts the wheels throughout).
    slip_detect : fraction, > 0
        Least difference between the two wheels' ratios of measured to
        commanded ground speed that counts as slip. Compared only after two
        control ticks whose wheel commands changed by at most half of what
        the wheels can slew in a tick (``wheel_accel``), with both
        commanded wheel speeds at least ``creep_speed``, so acceleration and
        braking are not mistaken for slip.
    pose_filter : bool
        Steer by an estimate of the pose instead of the pose seen (needs the
        measured yaw rate): a scalar Kalman filter per channel (the two
        coordinates; the heading) that carries the estimate between ticks
        with the measured forward and sideways speed and the yaw rate
        (trapezoidal) and
        weighs each pose seen by the noise it shows: the noise variance is
        the running mean (over ``noise_window`` ticks) of the squared
        innovations less the estimate's own variance. Poses that agree with
        the measured motion to within the process noise are taken as they
        are (gain 1: an undisturbed run is the same run as without the
        filter); noise of sigma = 0.05 u / 0.5 deg is cut to about 0.016 u /
        0.12 deg. False steers by the pose seen.
    pose_process_noise : u per tick, > 0
        How far the motion carried forward may miss the true position in
        one control tick (the drive's wheels ramp within a tick; measured
        up to 0.005 u): the filter's process noise on each coordinate.
    heading_process_noise : rad per tick, > 0
        The same for the heading (measured up to 0.0004 rad).
    noise_window : ticks, >= 1
        Memory of the running mean of squared innovations.
    edge_margin : u, >= 0
        A path that ends within this of the floor's edge (a route point on
        the boundary, such as the seed floor's corner O) is driven to a goal
        moved this far inside the floor instead, along the path's last
        ``edge_ramp`` (u): the robot stops inside the goal tolerance without
        its centre's noise-driven wobble crossing the edge. Only once the
        controller has seen slip or pose noise
        (:attr:`~controllers.pursuit.PurePursuitController.disturbed`): an
        undisturbed robot stops on the end to a hair without touching. Needs the floor's
        bounds (:class:`~controllers.pursuit.PurePursuitController`'s
        ``bounds``); 0 drives to the end itself. At most ``goal_tolerance / 2``
        so the moved goal stays inside the tolerance. Of the move, the part
        along the path's last heading (stopping short) is capped at
        ``0.4 * goal_tolerance``, so that a robot that falls short of its
        schedule and creeps in still stops within the tolerance.
    edge_ramp : u, > 0
        Arc length over which the goal's move is blended in (long enough for
        the pursuit to follow it at speed: its lateral response takes a few
        lookahead lengths).
    track_width : u
        The robot's wheel track ``b``, for the slip margin and the slip detection.
    wheel_accel : u/s^2
        The robot's wheel slew rate, for the slip detection's steadiness test.
    """

    lookahead_gain: float = 0.6
    lookahead_min: float = 2.0
    lookahead_max: float = 5.0
    speed_margin: float = 0.01
    radius_margin: float = 0.0001
    max_decel: float = 10.0
    goal_decel: float = 10.0
    creep_speed: float = 0.2
    goal_tolerance: float = 0.1
    preview_time: float = 0.02
    ramp_time: float = 0.05
    max_curvature: float = 1.0 / 9.5
    progress_window: float = 3.0
    schedule_lead: float = 1.0 / 60.0
    schedule_lag: float = 1.0 / 480.0
    stop_speed: float = 0.01
    limit_turn_speed: bool = True
    slip_margin: float = 0.0
    slip_allowance: float = 0.05
    slip_detect: float = 0.005
    pose_filter: bool = True
    pose_process_noise: float = 0.01
    heading_process_noise: float = 0.001
    noise_window: float = 20.0
    edge_margin: float = 0.05
    edge_ramp: float = 10.0
    track_width: float = 4.0
    wheel_accel: float = 20.0

    def __post_init__(self) -> None:
        _check("lookahead_gain", self.lookahead_gain, 0.0)
        _check("lookahead_min", self.lookahead_min, 0.0, lo_open=True)
        _check("lookahead_max", self.lookahead_max, self.lookahead_min)
        _check("speed_margin", self.speed_margin, 0.0, 0.5)
        _check("radius_margin", self.radius_margin, 0.0, 0.5)
        _check("max_decel", self.max_decel, 0.0, lo_open=True)
        _check("goal_decel", self.goal_decel, 0.0, lo_open=True)
        _check("creep_speed", self.creep_speed, 0.0, lo_open=True)
        _check("goal_tolerance", self.goal_tolerance, 0.0, lo_open=True)
        _check("preview_time", self.preview_time, 0.0, 1.0)
        _check("ramp_time", self.ramp_time, 0.0, 2.0)
        _check("max_curvature", self.max_curvature, 0.0, lo_open=True)
        _check("progress_window", self.progress_window, 0.0, lo_open=True)
        _check("schedule_lead", self.schedule_lead, 0.0, 1.0)
        _check("schedule_lag", self.schedule_lag, 0.0, 1.0)
        _check("stop_speed", self.stop_speed, 0.0, lo_open=True)
        _check("slip_margin", self.slip_margin, 0.0, MAX_SLIP_MARGIN)
        _check("slip_allowance", self.slip_allowance, 0.0, MAX_SLIP_MARGIN)
        _check("slip_detect", self.slip_detect, 0.0, 1.0, lo_open=True)
        _check("pose_process_noise", self.pose_process_noise, 0.0, lo_open=True)
        _check("heading_process_noise", self.heading_process_noise, 0.0, lo_open=True)
        _check("noise_window", self.noise_window, 1.0)
        _check("edge_margin", self.edge_margin, 0.0, 0.5 * self.goal_tolerance)
        _check("edge_ramp", self.edge_ramp, 0.0, lo_open=True)
        _check("track_width", self.track_width, 0.0, lo_open=True)
        _check("wheel_accel", self.wheel_accel, 0.0, lo_open=True)
        for flag in ("limit_turn_speed", "pose_filter"):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f"PursuitParams.{flag} must be a bool, got {getattr(self, flag)!r}")
