"""A planar range sensor (2-D lidar) on the robot: pymunk segment queries.

Each scan casts ``beams`` rays from the robot's centre, evenly over 360
degrees with the first along its heading, each ``range`` (u) long, against
every shape in the space but the robot's own and the floor's edge walls
(those stand just outside the bounds for the simulation's sake and are no
obstacle; see :mod:`sim.world`): static obstacles, obstacles that have
appeared, movers, other robots. A measured range has Gaussian noise of
standard deviation ``noise`` (u) from a seeded generator, clipped to
``[0, range]``; a beam that hits nothing within ``range`` returns no hit.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pymunk

from arcpath.planner.geometry import Point
from arcpath.planner.scene import SensorParams

from .world import WALL_TYPE

__all__ = ["Scan", "Sensor", "beam_angles", "scan_due"]


def beam_angles(params: SensorParams, heading: float) -> np.ndarray:
    """World-frame angles (rad) of the beams of a sensor whose robot heads ``heading`` (rad)."""
    return heading + 2.0 * math.pi * np.arange(params.beams, dtype=float) / params.beams


def scan_due(params: SensorParams, t: float, last: float | None) -> bool:
    """Whether a scan is due at time ``t`` (s) after the last one at ``last``
    (s; None before the first): scans fall at ``k / rate``, the first at 0;
    a step that passes one scans at its end."""
    if last is None:
        return True
    k_last = math.floor(last * params.rate + 1e-9)
    return math.floor(t * params.rate + 1e-9) > k_last


@dataclass(frozen=True, slots=True)
class Scan:
    """One sweep of the sensor.

    Attributes
    ----------
    t : s
    origin : (x, y), u
        The sensor's (the robot's centre's) position, world frame.
    heading : rad
        The robot's heading.
    angles : (beams,) array, rad
        Each beam's world-frame angle.
    ranges : (beams,) array, u
        Measured range of each beam (noise included); ``inf`` where it hit nothing.
    points : (beams, 2) array, u
        World-frame hit point of each beam, ``origin + range * (cos, sin)``; NaN where no hit.

    The arrays are read-only.
    """

    t: float
    origin: Point
    heading: float
    angles: np.ndarray
    ranges: np.ndarray
    points: np.ndarray

    @property
    def hits(self) -> np.ndarray:
        """Which beams hit something (bool, (beams,))."""
        return np.isfinite(self.ranges)

    def hit_points(self) -> np.ndarray:
        """The world-frame points (u) of the beams that hit, (k, 2)."""
        return self.points[self.hits]


class Sensor:
    """A range sensor casting rays in ``space``, blind to the shapes of
    ``ignore_bodies`` (the robot's own) and to the floor's edge walls.

    Its noise generator is seeded with ``params.seed``: the same scans in
    the same order give the same noise.
    """

    def __init__(self, params: SensorParams, space: pymunk.Space, ignore_bodies: Iterable[pymunk.Body] = ()) -> None:
        self.params = params
        self.space = space
        self._ignore = tuple(ignore_bodies)
        self._rng = np.random.default_rng(params.seed)

    def _seen(self, shape: pymunk.Shape) -> bool:
        return shape.collision_type != WALL_TYPE and not any(shape.body is b for b in self._ignore)

    def true_ranges(self, origin: Point, angles: np.ndarray) -> np.ndarray:
        """Noise-free range (u) along each angle from ``origin``: the first
        seen shape each ray of length ``range`` meets; ``inf`` for none."""
        reach = self.params.range
        ox, oy = float(origin[0]), float(origin[1])
        out = np.full(angles.shape, math.inf)
        no_filter = pymunk.ShapeFilter()
        for i, a in enumerate(angles.tolist()):
            end = (ox + reach * math.cos(a), oy + reach * math.sin(a))
            best = math.inf
            for info in self.space.segment_query((ox, oy), end, 0.0, no_filter):
                if info.shape is not None and self._seen(info.shape) and info.alpha < best:
                    best = info.alpha
            if best <= 1.0:
                out[i] = best * reach
        return out

    def scan(self, t: float, origin: Point, heading: float) -> Scan:
        """A scan at time ``t`` (s) from ``origin`` (u) with the robot heading ``heading`` (rad)."""
        p = self.params
        angles = beam_angles(p, heading)
        ranges = self.true_ranges(origin, angles)
        noise = self._rng.standard_normal(p.beams) * p.noise  # drawn every scan, hit or not
        hit = np.isfinite(ranges)
        if p.noise > 0.0:
            ranges = np.where(hit, np.clip(ranges + noise, 0.0, p.range), ranges)
        points = np.full((p.beams, 2), math.nan)
        points[hit, 0] = origin[0] + ranges[hit] * np.cos(angles[hit])
        points[hit, 1] = origin[1] + ranges[hit] * np.sin(angles[hit])
        for arr in (angles, ranges, points):
            arr.setflags(write=False)
        return Scan(float(t), (float(origin[0]), float(origin[1])), float(heading), angles, ranges, points)
