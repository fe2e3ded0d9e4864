"""The seed paper's speed law: v0 on straights, v(rho) on arcs."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import Path

__all__ = ["SpeedLaw", "path_time", "turn_speed_limit"]


def turn_speed_limit(rho, v0: float = 5.0, turn_a: float = 10.0, turn_b: float = 0.1):
    """Fastest safe speed (u/s) on an arc of radius ``rho`` (u).

    ``v(rho) = v0 / (1 + exp(turn_a - turn_b * rho**2))``. Accepts a float or
    an array; an infinite radius gives ``v0``.

    >>> turn_speed_limit(10.0)
    2.5
    >>> round(turn_speed_limit(13.0), 4)
    4.9946
    """
    rho = np.asarray(rho, dtype=float)
    with np.errstate(over="ignore"):
        out = v0 / (1.0 + np.exp(turn_a - turn_b * rho * rho))
    return float(out) if out.ndim == 0 else out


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
