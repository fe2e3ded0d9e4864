"""Line–arc paths: the value types every arcpath package shares.

Coordinates are scene units (u), angles radians, arc length ``s`` in u from
the start of a segment or path. Headings are measured counter-clockwise from
the +x axis. Curvature is signed: positive turns left (counter-clockwise).

>>> p = Path((Line((0.0, 0.0), (10.0, 0.0)),
...           Arc(center=(10.0, 5.0), radius=5.0, start_angle=-math.pi / 2, sweep=math.pi / 2)))
>>> round(p.length, 6)
17.853982
>>> p.point_at(17.853982)
(15.0, 5.0)
>>> round(p.heading_at(12.0), 6), p.curvature_at(12.0)
(0.4, 0.2)
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Arc", "Line", "Path", "Point", "Segment", "wrap_angle"]

Point = tuple[float, float]


def wrap_angle(angle: float) -> float:
    """Wrap an angle (rad) into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True, slots=True)
class Line:
    """A straight segment from ``start`` to ``end`` (u)."""

    start: Point
    end: Point

    @property
    def length(self) -> float:
        """Length (u)."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def heading(self) -> float:
        """Direction of travel (rad); 0 for a zero-length line."""
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    @property
    def start_heading(self) -> float:
        return self.heading

    @property
    def end_heading(self) -> float:
        return self.heading

    def point_at(self, s: float) -> Point:
        """Point at arc length ``s`` (u) from the start, clamped to the segment."""
        length = self.length
        if length == 0.0:
            return self.start
        t = min(max(s / length, 0.0), 1.0)
        return (
            self.start[0] + t * (self.end[0] - self.start[0]),
            self.start[1] + t * (self.end[1] - self.start[1]),
        )

    def heading_at(self, s: float) -> float:
        """Heading (rad) at arc length ``s``."""
        return self.heading

    def curvature_at(self, s: float) -> float:
        """Signed curvature (1/u): always 0 on a line."""
        return 0.0


@dataclass(frozen=True, slots=True)
class Arc:
    """A circular arc.

    Parameters
    ----------
    center : (x, y), u
    radius : u, > 0
    start_angle : rad
        Polar angle of the start point about ``center``.
    sweep : rad
        Signed angle swept: positive is counter-clockwise (a left turn).
    """

    center: Point
    radius: float
    start_angle: float
    sweep: float

    @property
    def direction(self) -> str:
        """``"ccw"`` or ``"cw"``."""
        return "ccw" if self.sweep >= 0.0 else "cw"

    @property
    def sign(self) -> float:
        """+1 for counter-clockwise, -1 for clockwise."""
        return 1.0 if self.sweep >= 0.0 else -1.0

    @property
    def end_angle(self) -> float:
        """Polar angle (rad) of the end point about ``center``."""
        return self.start_angle + self.sweep

    @property
    def length(self) -> float:
        """Arc length (u)."""
        return self.radius * abs(self.sweep)

    def _point_at_angle(self, angle: float) -> Point:
        return (
            self.center[0] + self.radius * math.cos(angle),
            self.center[1] + self.radius * math.sin(angle),
        )

    @property
    def start(self) -> Point:
        return self._point_at_angle(self.start_angle)

    @property
    def end(self) -> Point:
        return self._point_at_angle(self.end_angle)

    @property
    def start_heading(self) -> float:
        return wrap_angle(self.start_angle + self.sign * math.pi / 2.0)

    @property
    def end_heading(self) -> float:
        return wrap_angle(self.end_angle + self.sign * math.pi / 2.0)

    def _angle_at(self, s: float) -> float:
        s = min(max(s, 0.0), self.length)
        return self.start_angle + self.sign * s / self.radius

    def point_at(self, s: float) -> Point:
        """Point at arc length ``s`` (u) from the start, clamped to the arc."""
        return self._point_at_angle(self._angle_at(s))

    def heading_at(self, s: float) -> float:
        """Heading (rad) at arc length ``s``."""
        return wrap_angle(self._angle_at(s) + self.sign * math.pi / 2.0)

    def curvature_at(self, s: float) -> float:
        """Signed curvature (1/u): +1/radius counter-clockwise, -1/radius clockwise."""
        return self.sign / self.radius


Segment = Line | Arc


@dataclass(frozen=True, slots=True)
class Path:
    """A sequence of :class:`Line` and :class:`Arc` segments driven in order."""

    segments: tuple[Segment, ...]
    _cumulative: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        acc = [0.0]
        for seg in self.segments:
            acc.append(acc[-1] + seg.length)
        object.__setattr__(self, "_cumulative", tuple(acc))

    @classmethod
    def concat(cls, paths: Iterable[Path]) -> Path:
        """Join paths end to end (their joints are not checked here)."""
        segs: list[Segment] = []
        for p in paths:
            segs.extend(p.segments)
        return cls(tuple(segs))

    @property
    def length(self) -> float:
        """Total length (u)."""
        return self._cumulative[-1]

    @property
    def start(self) -> Point:
        return self.segments[0].start

    @property
    def end(self) -> Point:
        return self.segments[-1].end

    @property
    def segment_starts(self) -> tuple[float, ...]:
        """Arc length (u) at which each segment starts, plus the total at the end."""
        return self._cumulative

    def locate(self, s: float) -> tuple[int, float]:
        """Index of the segment holding arc length ``s`` and ``s`` local to it."""
        if not self.segments:
            raise ValueError("empty path")
        s = min(max(s, 0.0), self.length)
        i = bisect.bisect_right(self._cumulative, s) - 1
        i = min(max(i, 0), len(self.segments) - 1)
        return i, s - self._cumulative[i]

    def point_at(self, s: float) -> Point:
        """Point (u) at arc length ``s`` (u), clamped to the path."""
        i, local = self.locate(s)
        return self.segments[i].point_at(local)

    def heading_at(self, s: float) -> float:
        """Heading (rad) at arc length ``s``."""
        i, local = self.locate(s)
        return self.segments[i].heading_at(local)

    def curvature_at(self, s: float) -> float:
        """Signed curvature (1/u) at arc length ``s``."""
        i, local = self.locate(s)
        return self.segments[i].curvature_at(local)

    def sample(self, step: float = 1.0) -> np.ndarray:
        """Points every ``step`` u or closer, each segment's ends included: (N, 2)."""
        if step <= 0.0:
            raise ValueError(f"sample step must be > 0, got {step}")
        pts: list[Point] = []
        for seg in self.segments:
            n = max(1, math.ceil(seg.length / step))
            for k in range(n):
                pts.append(seg.point_at(seg.length * k / n))
        if self.segments:
            pts.append(self.end)
        return np.asarray(pts, dtype=float).reshape(-1, 2)

    def segment_times(self, arc_speed: Callable[[float], float], line_speed: float) -> list[float]:
        """Time (s) to drive each segment at ``line_speed`` on lines and
        ``arc_speed(radius)`` on arcs (u/s), with instantaneous speed changes."""
        out = []
        for seg in self.segments:
            if isinstance(seg, Arc):
                out.append(seg.length / arc_speed(seg.radius) if seg.length > 0 else 0.0)
            else:
                out.append(seg.length / line_speed)
        return out
