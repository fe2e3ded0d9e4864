"""The seed paper's speed law: v0 on straights, v(rho) on arcs."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .geometry import Path

__all__ = [
    "SpeedLaw",
    "SpeedLimits",
    "log_turn_pace",
    "path_time",
    "saturation_radius",
    "turn_exponent",
    "turn_pace",
    "turn_pace_slope",
    "turn_speed_limit",
]

#: exp() of more than this overflows a float; the pace is capped there (v ~ 1e-304 u/s).
_MAX_EXPONENT = 700.0


def turn_pace(rho, v0: float = 5.0, turn_a: float = 10.0, turn_b: float = 0.1):
    """Time per unit length (s/u) on an arc of radius ``rho`` (u): ``1 / v(rho)``.

    ``(1 + exp(turn_a - turn_b * rho**2)) / v0``, the one place the seed
    paper's turn law is written down. It stays finite for radii so small that
    v(rho) underflows to 0. A float gives a float (without NumPy's per-call
    overhead, for the search's inner loop); an array gives an array.

    >>> turn_pace(10.0)
    0.4
    """
    if isinstance(rho, (int, float)):
        return (1.0 + math.exp(min(turn_a - turn_b * rho * rho, _MAX_EXPONENT))) / v0
    rho = np.asarray(rho, dtype=float)
    return (1.0 + np.exp(np.minimum(turn_a - turn_b * rho * rho, _MAX_EXPONENT))) / v0


def turn_pace_slope(rho: float, v0: float = 5.0, turn_a: float = 10.0, turn_b: float = 0.1) -> float:
    """Derivative of :func:`turn_pace` in the radius (s/u per u) at ``rho`` (u):
    ``-2 turn_b rho exp(turn_a - turn_b rho**2) / v0``, and 0 where the pace
    is capped (the exponent beyond 700).

    >>> round(turn_pace_slope(10.0), 6)
    -0.4
    """
    e = turn_a - turn_b * rho * rho
    return 0.0 if e >= _MAX_EXPONENT else -2.0 * turn_b * rho * math.exp(e) / v0


def turn_exponent(rho: float, turn_a: float = 10.0, turn_b: float = 0.1) -> float:
    """The exponent ``turn_a - turn_b * rho**2`` of the turn law at radius ``rho`` (u), dimensionless."""
    return turn_a - turn_b * rho * rho


def log_turn_pace(rho: float, v0: float = 5.0, turn_a: float = 10.0, turn_b: float = 0.1) -> float:
    """``log`` of :func:`turn_pace` (log of s/u) at radius ``rho`` (u), uncapped and
    without overflow: ``logaddexp(0, turn_a - turn_b rho^2) - log(v0)``, finite for
    every finite input (``turn_pace`` itself caps the exponent at 700).

    >>> round(log_turn_pace(10.0), 12) == round(math.log(0.4), 12)
    True
    >>> round(log_turn_pace(10.0, turn_a=1010.0), 6)  # e^1000 / 5: beyond any float
    998.390562
    """
    e = turn_exponent(rho, turn_a, turn_b)
    return max(e, 0.0) + math.log1p(math.exp(-abs(e))) - math.log(v0)


def saturation_radius(law_or_a, turn_b: float | None = None, slack: float = 30.0) -> float:
    """Radius (u) from which the turn law is within ``e^-slack`` of the straight speed:
    ``sqrt((turn_a + slack) / turn_b)`` (the exponent at ``-slack``). Accepts a
    :class:`SpeedLaw` or ``(turn_a, turn_b)``. No arc wider than this can be
    meaningfully faster, so it bounds how far a time refinement widens a turn.

    >>> round(saturation_radius(SpeedLaw()), 4)
    20.0
    """
    if turn_b is None:
        turn_a, turn_b = law_or_a.turn_a, law_or_a.turn_b
    else:
        turn_a = law_or_a
    return math.sqrt(max(turn_a + slack, 0.0) / turn_b)


def turn_speed_limit(rho, v0: float = 5.0, turn_a: float = 10.0, turn_b: float = 0.1):
    """Fastest safe speed (u/s) on an arc of radius ``rho`` (u): ``1 /`` :func:`turn_pace`.

    ``v(rho) = v0 / (1 + exp(turn_a - turn_b * rho**2))``. Accepts a float or
    an array; an infinite radius gives ``v0``.

    >>> turn_speed_limit(10.0)
    2.5
    >>> round(turn_speed_limit(13.0), 4)
    4.995
    """
    out = 1.0 / np.asarray(turn_pace(np.asarray(rho, dtype=float), v0, turn_a, turn_b))
    return float(out) if out.ndim == 0 else out


class SpeedLimits(Protocol):
    """What the drive profile and the controllers read of a speed law: the top
    speed on a line (u/s) and the limit on an arc of radius ``rho`` (u; float or
    array, the result alike). :class:`SpeedLaw` is one; so is the slip-aware law
    of :mod:`controllers.speed_profile`."""

    @property
    def straight(self) -> float: ...

    def turn_limit(self, rho: Any) -> Any: ...


@dataclass(frozen=True, slots=True)
class SpeedLaw:
    """Speed limits of the robot.

    Attributes
    ----------
    straight : u/s
        Top speed ``v0`` on a line.
    turn_a, turn_b : dimensionless, 1/u^2
        Coefficients of ``v(rho) = v0 / (1 + exp(turn_a - turn_b * rho^2))``.
    """

    straight: float = 5.0
    turn_a: float = 10.0
    turn_b: float = 0.1

    def __post_init__(self) -> None:
        for name in ("straight", "turn_a", "turn_b"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"speed.{name} must be finite, got {value}")
        if self.straight <= 0:
            raise ValueError(f"speed.straight must be > 0, got {self.straight}")
        if self.turn_b <= 0:
            raise ValueError(f"speed.turn_b must be > 0, got {self.turn_b}")

    def turn_limit(self, rho):
        """v(rho) in u/s for a radius ``rho`` in u (float or array)."""
        return turn_speed_limit(rho, self.straight, self.turn_a, self.turn_b)


def path_time(path: Path, law: SpeedLaw) -> float:
    """The paper's time (s) of ``path``: ``v0`` on lines and ``v(radius)`` on
    arcs (u/s), speed changes instantaneous, the robot's wheels ignored."""
    return float(sum(path.segment_times(law.turn_limit, law.straight)))
