"""Differential-drive kinematics: body speeds to wheel speeds and back.

A robot with track width ``b`` (u) and wheel (ground) speeds ``vl``, ``vr``
(u/s) moves at ``v = (vl + vr) / 2`` (u/s) and turns at
``omega = (vr - vl) / b`` (rad/s, positive counter-clockwise).
"""

from __future__ import annotations

import math

__all__ = ["body_speeds", "wheel_speeds"]


def wheel_speeds(v: float, omega: float, track_width: float, wheel_max: float) -> tuple[float, float]:
    """Wheel speeds (u/s) for a body speed ``v`` (u/s) and turn rate ``omega`` (rad/s).

    When a wheel would exceed ``wheel_max`` (u/s) both are scaled down by the
    same factor, which keeps the curvature ``omega / v`` (the path the robot
    drives) and only slows it.

    >>> wheel_speeds(2.5, 0.25, 4.0, 10.0)
    (2.0, 3.0)
    >>> wheel_speeds(5.0, 0.5, 4.0, 3.0)
    (2.0, 3.0)
    """
    if not (track_width > 0 and wheel_max > 0):
        raise ValueError(f"track_width and wheel_max must be > 0, got {track_width}, {wheel_max}")
    half = 0.5 * omega * track_width
    vl, vr = v - half, v + half
    top = max(abs(vl), abs(vr))
    if top > wheel_max:
        f = wheel_max / top
        vl, vr = vl * f, vr * f
    return vl, vr


def body_speeds(wheel_left: float, wheel_right: float, track_width: float) -> tuple[float, float]:
    """Body speed (u/s) and turn rate (rad/s) of wheel speeds (u/s) on a track ``b`` (u)."""
    if not (track_width > 0 and math.isfinite(track_width)):
        raise ValueError(f"track_width must be finite and > 0, got {track_width}")
    return 0.5 * (wheel_left + wheel_right), (wheel_right - wheel_left) / track_width
