"""Closed-form tangent and arc geometry for the tangent graph.

Pure functions on plain numbers and NumPy arrays. Lengths in u, angles in
radians. An *oriented circle* is a centre, a radius and an orientation
``s`` (+1: driven counter-clockwise, -1: clockwise); a radius of 0 is a point.

A path leaving oriented circle 1 and joining oriented circle 2 along a common
tangent satisfies ``p = c - s * r * n`` at both ends, where ``n`` is the left
normal of the direction of travel ``u``. Writing ``D = c2 - c1`` and
``k = s2 r2 - s1 r1`` gives ``D = u (L + i k)`` as complex numbers, so the
tangent exists when ``|D| >= |k|`` and has length ``L = sqrt(|D|^2 - k^2)``.
Where one circle reaches into the other by at most TOUCH_TOL (``|k| - |D|``:
round-off of a point on its circle, or two circles the time refinement widened
until they touch) they touch: the tangent has length 0 and one point, at most
TOUCH_TOL off either circle.
"""

from __future__ import annotations

import math

import numpy as np

from .tolerances import TOUCH_TOL

__all__ = [
    "ccw_gap",
    "circle_circle_angles",
    "circle_line_angles",
    "point_segment_distance",
    "tangent_segments",
]

TWO_PI = 2.0 * math.pi


def tangent_segments(c1, r1, s1, c2, r2, s2):
    """Common tangents from oriented circles 1 to oriented circles 2 (vectorised).

    Parameters
    ----------
    c1, c2 : (N, 2) arrays of centres (u)
    r1, r2 : (N,) radii (u), >= 0
    s1, s2 : (N,) orientations, +1 or -1

    Returns
    -------
    p1, p2 : (N, 2) tangent points on circles 1 and 2 (u)
    length : (N,) segment lengths (u); NaN where no such tangent exists.

    >>> p1, p2, L = tangent_segments(np.array([[0., 0.]]), np.array([1.]), np.array([1.]),
    ...                              np.array([[10., 0.]]), np.array([1.]), np.array([1.]))
    >>> np.round(p1, 6).tolist(), np.round(p2, 6).tolist(), L.tolist()
    ([[0.0, -1.0]], [[10.0, -1.0]], [10.0])
    """
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    d = c2 - c1
    k = s2 * r2 - s1 * r1
    dd = d[:, 0] ** 2 + d[:, 1] ** 2
    disc = dd - k * k
    # A point exactly on the other circle gives disc ~ 0 with round-off of either sign, and so do
    # two circles touching (from inside or outside) at a placement the refinement optimised to
    # the limit. Where one reaches into the other by at most TOUCH_TOL (|k| - |d| = -disc /
    # (|d| + |k|), u) they touch: the tangent has length 0, and both its ends are the point
    # between the two circles' nearest points, weighted by the radii (a point stays itself).
    clamped = (disc < 0) & (disc >= -TOUCH_TOL * (np.sqrt(dd) + np.abs(k)))
    disc = np.where(clamped, 0.0, disc)
    ok = (disc >= 0) & (dd > 0)
    L = np.sqrt(np.where(ok, disc, 0.0))
    dz = d[:, 0] + 1j * d[:, 1]
    denom = L + 1j * k
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(ok, dz / np.where(denom == 0, 1.0, denom), 0.0)
        # Touching, |dz / denom| = |d| / |k| is not 1: unscaled, the points would lie r |1 - |d| / |k||
        # off their circles, 135 times the reach for two radius 13 circles 0.1 apart.
        size = np.abs(u)
        u = np.where(clamped & ok, u / np.where(size == 0, 1.0, size), u)
    ux, uy = u.real, u.imag
    nx, ny = -uy, ux
    p1 = np.stack([c1[:, 0] - s1 * r1 * nx, c1[:, 1] - s1 * r1 * ny], axis=1)
    p2 = np.stack([c2[:, 0] - s2 * r2 * nx, c2[:, 1] - s2 * r2 * ny], axis=1)
    total = r1 + r2
    w = np.where(total > 0, r1 / np.where(total > 0, total, 1.0), 0.5)[:, None]
    joint = p1 + w * (p2 - p1)
    touch = (clamped & ok)[:, None]
    p1 = np.where(touch, joint, p1)
    p2 = np.where(touch, joint, p2)
    return p1, p2, np.where(ok, L, np.nan)


def point_segment_distance(p, a, b):
    """Distance (u) from points ``p`` to segments ``a``-``b`` (broadcasting, (..., 2))."""
    p = np.asarray(p, dtype=float)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ab = b - a
    ap = p - a
    denom = np.sum(ab * ab, axis=-1)
    t = np.where(denom > 0, np.sum(ap * ab, axis=-1) / np.where(denom > 0, denom, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.hypot(*(p - closest).swapaxes(0, -1))


def circle_line_angles(center, radius, a, b):
    """Polar angles (rad) where the circle crosses the infinite line through ``a``, ``b``."""
    cx, cy = center
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - cx, a[1] - cy
    A = dx * dx + dy * dy
    if A == 0:
        return []
    B = 2 * (fx * dx + fy * dy)
    C = fx * fx + fy * fy - radius * radius
    disc = B * B - 4 * A * C
    if disc < 0:
        return []
    sq = math.sqrt(disc)
    out = []
    for t in ((-B - sq) / (2 * A), (-B + sq) / (2 * A)):
        out.append(math.atan2(fy + t * dy, fx + t * dx))
    return out


def circle_circle_angles(c1, r1, c2, r2):
    """Polar angles (rad), about ``c1``, where circle 1 crosses circle 2."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    dist = math.hypot(dx, dy)
    if dist == 0 or dist > r1 + r2 or dist < abs(r1 - r2) or r1 == 0:
        return []
    cos_a = (r1 * r1 + dist * dist - r2 * r2) / (2 * r1 * dist)
    cos_a = min(1.0, max(-1.0, cos_a))
    base = math.atan2(dy, dx)
    half = math.acos(cos_a)
    return [base - half, base + half]


def ccw_gap(from_angle, to_angle):
    """Counter-clockwise angle (rad) from ``from_angle`` to ``to_angle``, in [0, 2 pi)."""
    return np.mod(np.asarray(to_angle) - np.asarray(from_angle), TWO_PI)
