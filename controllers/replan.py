"""When to replan: keep the path, replan it, or stop and let a mover pass.

At each sensor update the robot asks :func:`decide` about the path ahead of
it (from its progress ``s`` to ``s + window``, u):

* **replan** when a sensed static obstacle of its map (:mod:`planner.sensed`)
  comes closer to that stretch than the scene's clearance (less
  :data:`~planner.tolerances.CLEARANCE_TOL`): the exact distance of the
  independent checker (:func:`planner.checker.check_path`) on the stretch;
* **stop** (yield) when a moving track, predicted at constant velocity over
  ``horizon`` s, comes within the robot's radius plus its own plus ``margin``
  of where the robot will be on the path at the same instant, the robot
  going on at ``max(speed, go_speed)``. Movers are waited for, not planned
  round: a walker's plan is stale within seconds, and the protective field
  (:mod:`controllers.protective`) keeps the robot short of whatever it sees
  in the way;
* **keep** otherwise.

Static obstacles beat movers: a blocked path is replanned first.
Pure functions of numbers and planner types: no pymunk, no state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from arcpath.planner.checker import check_path
from arcpath.planner.geometry import Arc, Line, Path, Point, Segment
from arcpath.planner.params import check_range
from arcpath.planner.scene import Obstacle, Scene
from arcpath.planner.sensed import Track

from .pursuit import Pose

__all__ = ["ACTIONS", "Decision", "ReplanParams", "decide", "path_window"]

#: What :func:`decide` may answer.
ACTIONS = ("keep", "replan", "stop")


@dataclass(frozen=True, slots=True)
class ReplanParams:
    """The decision's parameters.

    Attributes
    ----------
    window : u, > 0
        Length of the path ahead that is checked against the map.
    horizon : s, > 0
        How far ahead movers are predicted.
    step : s, > 0
        Time between two predicted instants.
    margin : u, >= 0
        Room kept between the robot's and a mover's footprints at the predicted instants.
    go_speed : u/s, > 0
        The least speed the robot is assumed to go on at (a robot that stands
        must still see whether it could go).
    """

    window: float = 60.0
    horizon: float = 3.0
    step: float = 0.1
    margin: float = 1.0
    go_speed: float = 2.5

    def __post_init__(self) -> None:
        o = "ReplanParams"
        check_range(o, "window", self.window, 0.0, lo_open=True)
        check_range(o, "horizon", self.horizon, 0.0, 60.0, lo_open=True)
        check_range(o, "step", self.step, 0.0, self.horizon, lo_open=True)
        check_range(o, "margin", self.margin, 0.0, lo_open=False)
        check_range(o, "go_speed", self.go_speed, 0.0, lo_open=True)


@dataclass(frozen=True, slots=True)
class Decision:
    """What to do.

    Attributes
    ----------
    action : one of :data:`ACTIONS`
    reason : one line; "" for keep
    obstacle : name of the sensed obstacle in the way (replan), or the
        mover's track id as ``"track N"`` (stop); None for keep
    at : (x, y), u: where on the path it is in the way, or None
    """

    action: str
    reason: str = ""
    obstacle: str | None = None
    at: Point | None = None

    def __post_init__(self) -> None:
        if self.action not in ACTIONS:
            raise ValueError(f"unknown action {self.action!r} (one of {', '.join(ACTIONS)})")


KEEP = Decision("keep")


def _cut(seg: Segment, a: float, b: float) -> Segment:
    """The part of ``seg`` from arc length ``a`` to ``b`` (u, 0 <= a < b <= length)."""
    if isinstance(seg, Line):
        return Line(seg.point_at(a), seg.point_at(b))
    assert isinstance(seg, Arc)
    sign = 1.0 if seg.sweep >= 0 else -1.0
    return Arc(seg.center, seg.radius, seg.start_angle + sign * a / seg.radius, sign * (b - a) / seg.radius)


def path_window(path: Path, s0: float, s1: float) -> Path | None:
    """The stretch of ``path`` from arc length ``s0`` to ``s1`` (u, clamped to
    the path), or None when it has no length."""
    s0, s1 = max(s0, 0.0), min(s1, path.length)
    if s1 <= s0:
        return None
    segs = []
    for seg, start in zip(path.segments, path.segment_starts):
        a, b = max(s0 - start, 0.0), min(s1 - start, seg.length)
        if b > a:
            segs.append(_cut(seg, a, b))
    return Path(tuple(segs)) if segs else None


def _blocking(stretch: Path, obstacles: Sequence[Obstacle], scene: Scene) -> Decision | None:
    """A replan decision for the sensed obstacle within the clearance of
    ``stretch`` that it meets first (its earliest segment; then the nearest)."""
    big = 1e9
    best: tuple[int, float, Obstacle, Point | None] | None = None
    for ob in obstacles:
        probe = scene.with_changes(obstacles=(ob,), bounds=(-big, -big, big, big), points=())
        for f in check_path(stretch, probe).findings:
            if f.kind != "clearance":
                continue
            key = (f.segment if f.segment is not None else 0, f.value)
            if best is None or key < best[:2]:
                best = (key[0], key[1], ob, f.position)
    if best is None:
        return None
    _, gap, ob, where = best
    at = f" at ({where[0]:.1f}, {where[1]:.1f})" if where is not None else ""
    return Decision(
        "replan",
        f"{ob.name!r} comes {gap:.2f} u from the path ahead{at} (clearance {scene.clearance:g} u)",
        ob.name,
        where,
    )


def _conflict(
    pose: Pose, speed: float, path: Path, s: float, movers: Sequence[Track], robot_radius: float, params: ReplanParams
) -> Decision | None:
    """A stop decision for the first moving track predicted into the robot's way."""
    go = max(speed, params.go_speed)
    n = math.floor(params.horizon / params.step + 1e-9)
    for tr in movers:
        if tr.static or math.isnan(tr.surface_speed):  # planned round, or not yet known to move
            continue
        reach = robot_radius + tr.radius + params.margin
        for k in range(n + 1):
            dt = k * params.step
            rx, ry = path.point_at(min(s + go * dt, path.length)) if k else (pose.x, pose.y)
            mx, my = tr.predict(dt)
            if math.hypot(mx - rx, my - ry) < reach:
                return Decision(
                    "stop",
                    f"mover (track {tr.id}, {tr.speed:.2f} u/s) predicted {math.hypot(mx - rx, my - ry):.2f} u "
                    f"from the robot's way at ({rx:.1f}, {ry:.1f}) in {dt:.1f} s",
                    f"track {tr.id}",
                    (rx, ry),
                )
    return None


def decide(
    pose: Pose,
    speed: float,
    path: Path,
    s: float,
    obstacles: Sequence[Obstacle],
    movers: Sequence[Track],
    scene: Scene,
    robot_radius: float,
    params: ReplanParams = ReplanParams(),
) -> Decision:
    """Keep, replan or stop, for a robot at ``pose`` going ``speed`` (u/s, >= 0)
    at progress ``s`` (u) along ``path``, whose map adds ``obstacles`` (the
    sensed static ones) to ``scene``'s known floor and which tracks ``movers``
    (moving tracks are predicted; static ones are ignored here, their
    obstacles being in ``obstacles``). ``robot_radius`` (u) is its footprint.
    See the module docstring for the rules.

    >>> straight = Path((Line((0.0, 0.0), (100.0, 0.0)),))
    >>> decide(Pose(0.0, 0.0, 0.0), 2.0, straight, 0.0, (), (), Scene("s", (0, -50, 100, 50), 5.0, 5.0), 1.0).action
    'keep'
    """
    if not (math.isfinite(speed) and speed >= 0.0):
        raise ValueError(f"speed must be finite and >= 0, got {speed!r}")
    if not math.isfinite(s):
        raise ValueError(f"progress must be finite, got {s!r}")
    stretch = path_window(path, s, s + params.window)
    if stretch is not None:
        found = _blocking(stretch, obstacles, scene)
        if found is not None:
            return found
    found = _conflict(pose, speed, path, s, movers, robot_radius, params)
    return found if found is not None else KEEP
