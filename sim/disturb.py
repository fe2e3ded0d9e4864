"""Seeded disturbances of a simulated run: wheel slip, lateral pushes, pose noise.

Real AGVs slip and their odometry drifts. A :class:`Disturbance` says how
much; a :class:`Disturber` (one per run, seeded) applies it:

* **wheel slip** -- each wheel loses a fraction of its commanded speed, drawn
  uniformly in ``[0, slip]`` independently for the two wheels and held for a
  random time (exponential, mean ``slip_hold`` s), so the robot both slows
  and turns tighter or wider than commanded;
* **lateral pushes** -- impulses of ``push`` (mass u/s) at the body's centre,
  square to its heading, to a random side, arriving at random (a Poisson
  process of ``push_rate`` per s);
* **pose noise** -- the controller sees the pose with Gaussian noise of
  ``pose_sigma`` (u) on each coordinate and ``heading_sigma`` (rad) on the
  heading, drawn afresh at every control tick.

The monitors never see any of this: they judge the body's true state.
The three effects draw from separate streams of one seed, so switching one
off leaves the others' draws unchanged.

Units: u, s, rad, mass u/s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from arcpath.planner.params import check_range

__all__ = ["Disturbance", "Disturber", "parse_disturbance"]


@dataclass(frozen=True, slots=True)
class Disturbance:
    """How much a run is disturbed; all zero (the default) is an undisturbed run.

    Attributes
    ----------
    slip : fraction in [0, 0.95]
        Most of a wheel's commanded speed that slip may take away.
    slip_hold : s, > 0
        Mean time a wheel's slip stays the same before it is drawn again.
    push : mass u/s, >= 0
        Size of each lateral impulse.
    push_rate : 1/s, >= 0
        Mean number of pushes per second.
    pose_sigma : u, >= 0
        Standard deviation of the noise on each coordinate of the pose the controller sees.
    heading_sigma : rad, >= 0
        Standard deviation of the noise on the heading the controller sees.
    seed : int
        Seed of the random draws.
    """

    slip: float = 0.0
    slip_hold: float = 0.5
    push: float = 0.0
    push_rate: float = 0.0
    pose_sigma: float = 0.0
    heading_sigma: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        o = "Disturbance"
        check_range(o, "slip", self.slip, 0.0, 0.95, lo_open=False)
        check_range(o, "slip_hold", self.slip_hold, 0.0, lo_open=True)
        for name in ("push", "push_rate", "pose_sigma", "heading_sigma"):
            check_range(o, name, getattr(self, name), 0.0, lo_open=False)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"Disturbance.seed must be an integer >= 0, got {self.seed!r}")

    @property
    def active(self) -> bool:
        """True when anything is disturbed."""
        return bool(self.slip or (self.push and self.push_rate) or self.pose_sigma or self.heading_sigma)

    def with_seed(self, seed: int) -> Disturbance:
        """The same disturbance with another seed."""
        return dataclasses.replace(self, seed=seed)

    def spec(self) -> str:
        """The ``--disturb`` text of this disturbance (see :func:`parse_disturbance`)."""
        parts = []
        if self.slip:
            parts.append(f"slip={self.slip:g}")
        if self.push and self.push_rate:
            parts.append(f"push={self.push:g}@{self.push_rate:g}")
        if self.pose_sigma or self.heading_sigma:
            parts.append(f"pose={self.pose_sigma:g}/{math.degrees(self.heading_sigma):g}deg")
        return ",".join(parts) or "none"


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{what}: expected a finite number, got {text!r}")
    return value


def _angle(text: str, what: str) -> float:
    """An angle (rad); a ``deg`` suffix means degrees."""
    t = text.strip().lower()
    if t.endswith("deg"):
        return math.radians(_number(t[:-3], what))
    if t.endswith("rad"):
        t = t[:-3]
    return _number(t, what)


def parse_disturbance(text: str, seed: int = 0) -> Disturbance:
    """A :class:`Disturbance` from ``--disturb`` text, e.g. ``slip=0.05,push=50@0.2,pose=0.05/0.5deg``.

    Comma-separated ``key=value`` items, each at most once:

    ``slip=F``           slip fraction ``F`` (0 <= F <= 0.95)
    ``push=J@R``         impulses of ``J`` (mass u/s) at ``R`` per second
    ``pose=S/H``         pose noise: ``S`` (u) on each coordinate, ``H`` on the
                         heading (rad, or degrees with a ``deg`` suffix)
    ``hold=T``           mean slip hold time ``T`` (s; default 0.5)

    ``none`` (or an empty text) is no disturbance.

    Raises
    ------
    ValueError : one line naming the item that is wrong
    """
    fields: dict[str, float] = {}
    body = text.strip()
    if body.lower() in ("", "none"):
        return Disturbance(seed=seed)
    seen: set[str] = set()
    for item in body.split(","):
        key, sep, value = item.strip().partition("=")
        key = key.strip().lower()
        if not sep or not value.strip():
            raise ValueError(f"disturbance item {item.strip()!r}: expected key=value (slip, push, pose, hold)")
        if key in seen:
            raise ValueError(f"disturbance item {key!r} given twice")
        seen.add(key)
        if key == "slip":
            fields["slip"] = _number(value, "slip")
        elif key == "hold":
            fields["slip_hold"] = _number(value, "hold")
        elif key == "push":
            size, at, rate = value.partition("@")
            if not at:
                raise ValueError(f"push={value}: expected SIZE@RATE, e.g. push=50@0.2")
            fields["push"] = _number(size, "push size")
            fields["push_rate"] = _number(rate, "push rate")
        elif key == "pose":
            sigma, slash, heading = value.partition("/")
            fields["pose_sigma"] = _number(sigma, "pose sigma")
            fields["heading_sigma"] = _angle(heading, "heading sigma") if slash else 0.0
        else:
            raise ValueError(f"unknown disturbance {key!r} (known: slip, push, pose, hold)")
    return Disturbance(seed=seed, **fields)


class Disturber:
    """Applies one :class:`Disturbance` to one run; holds that run's random state.

    The run calls :meth:`observe` on the pose the controller is to see,
    :meth:`wheels` on the wheel set-points it commands, and :meth:`before_step`
    before every physics step (which may push the body).
    """

    def __init__(self, disturbance: Disturbance) -> None:
        self.d = disturbance
        slip_ss, push_ss, pose_ss = np.random.SeedSequence(disturbance.seed).spawn(3)
        self._slip_rng = np.random.default_rng(slip_ss)
        self._push_rng = np.random.default_rng(push_ss)
        self._pose_rng = np.random.default_rng(pose_ss)
        self._loss = [0.0, 0.0]
        self._redraw_at = [0.0, 0.0]
        self.pushes = 0

    def observe(self, x: float, y: float, heading: float) -> tuple[float, float, float]:
        """The pose (u, u, rad) the controller sees for the true one."""
        d = self.d
        if not (d.pose_sigma or d.heading_sigma):
            return x, y, heading
        nx, ny, nh = self._pose_rng.standard_normal(3)
        return x + d.pose_sigma * nx, y + d.pose_sigma * ny, heading + d.heading_sigma * nh

    def wheels(self, t: float, left: float, right: float) -> tuple[float, float]:
        """The wheel speeds (u/s) the ground takes at time ``t`` (s) for the commanded ones."""
        d = self.d
        if not d.slip:
            return left, right
        for k in (0, 1):
            if t >= self._redraw_at[k]:
                self._loss[k] = float(self._slip_rng.uniform(0.0, d.slip))
                self._redraw_at[k] = t + float(self._slip_rng.exponential(d.slip_hold))
        return left * (1.0 - self._loss[0]), right * (1.0 - self._loss[1])

    def before_step(self, body, dt: float) -> None:
        """Maybe push ``body`` (a pymunk body) during the next ``dt`` (s)."""
        d = self.d
        if not (d.push and d.push_rate):
            return
        if self._push_rng.random() >= -math.expm1(-d.push_rate * dt):
            return
        side = 1.0 if self._push_rng.random() < 0.5 else -1.0
        h = body.angle
        body.apply_impulse_at_world_point((-side * d.push * math.sin(h), side * d.push * math.cos(h)), body.position)
        self.pushes += 1
