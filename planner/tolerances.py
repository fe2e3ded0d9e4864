"""Every numerical tolerance arcpath uses, in one place.

All lengths are in scene units (u), angles in radians.
"""

from __future__ import annotations

__all__ = [
    "GEOMETRY_TOL",
    "ANGLE_TOL",
    "CLEARANCE_TOL",
    "JOIN_TOL",
    "HEADING_TOL",
    "LENGTH_MATCH_TOL",
    "WAYPOINT_TOL",
    "SPEED_TOL",
    "TRACKING_TOL",
]

#: Two points closer than this are the same point (u). Far above float64
#: round-off at 1e6-unit coordinates, far below anything a robot can resolve.
GEOMETRY_TOL: float = 1e-7

#: Two angles closer than this are the same angle (rad).
ANGLE_TOL: float = 1e-9

#: A path may come this much closer to an obstacle than the scene's clearance
#: (u). Tangent segments touch their own corner discs exactly, so comparisons
#: against the clearance need a little slack for round-off.
CLEARANCE_TOL: float = 1e-6

#: Consecutive segments of a path must meet within this distance (u).
JOIN_TOL: float = 1e-6

#: Headings at a joint must agree within this angle (rad) for G1 continuity.
HEADING_TOL: float = 1e-6

#: Reference lengths in the tests and the paper are quoted to 1e-4; we match
#: them to this (u).
LENGTH_MATCH_TOL: float = 1e-3

#: A route point counts as visited when the path passes within this (u).
WAYPOINT_TOL: float = 1e-6

#: The simulation's rollover monitor flags a measured speed only when it
#: exceeds the speed law's limit by more than this (u/s): float round-off in
#: the physics solver, far below any speed a margin is made of.
SPEED_TOL: float = 1e-6

#: A simulated robot tracks its path to this (u): the simulation's clearance
#: monitor flags a robot centre closer than ``clearance - TRACKING_TOL`` to an
#: obstacle, and clean runs keep their cross-track error below it.
TRACKING_TOL: float = 0.2
