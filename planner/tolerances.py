"""Every numerical tolerance arcpath uses, in one place.

All lengths are in scene units (u), angles in radians.
"""

from __future__ import annotations

__all__ = [
    "ANGLE_TOL",
    "CLEARANCE_TOL",
    "FLEET_LANE_MARGIN",
    "GEOMETRY_TOL",
    "HEADING_TOL",
    "HULL_MARGIN",
    "JOINT_DEVIATION",
    "JOIN_TOL",
    "LENGTH_MATCH_TOL",
    "MAX_COORDINATE",
    "OPTIMUM_MATCH_RTOL",
    "PLAN_MATCH_RTOL",
    "SENSED_CLUSTER_GAP",
    "SENSED_DEPTH",
    "SENSED_KNOWN_TOL",
    "SENSED_MARGIN",
    "SENSED_POINT_RADIUS",
    "SENSED_STATIC_SPEED",
    "SPEED_TOL",
    "STRAIGHT_CURVATURE",
    "TOUCH_TOL",
    "TRACKING_TOL",
    "WAYPOINT_TOL",
    "WITNESS_GAP_RTOL",
]

#: Two points closer than this are the same point (u). Far above float64
#: round-off at 1e6-unit coordinates, far below anything a robot can resolve.
GEOMETRY_TOL: float = 1e-7

#: How much farther apart (u) than the certified conflict check's threshold the fleet
#: planner puts two robots' lanes when it plans one round another
#: (:func:`planner.fleet.give_way_width`): room for the exact planner's round-off and
#: the polygon approximation of the bands, small against the 0.85 u the hand-made
#: lanes 8 u apart leave over the 7.65 u threshold of a separation of 6.
FLEET_LANE_MARGIN: float = 0.1

#: Two angles closer than this are the same angle (rad).
ANGLE_TOL: float = 1e-9

#: A path may come this much closer to an obstacle than the scene's clearance
#: (u). Tangent segments touch their own corner discs exactly, so comparisons
#: against the clearance need a little slack for round-off. Consequences, on
#: purpose: a gap of exactly 2 * clearance is open (and one of 2 * clearance
#: - 1e-9 too), one narrower than 2 * (clearance - CLEARANCE_TOL) is closed,
#: for a straight route through its middle and a turn through it alike (both
#: pass its two ends at half the gap: planner.graph.squeezed_circles).
#: Free arcs are cut where a circle meets the obstacles grown by
#: clearance - CLEARANCE_TOL / 2, so a circle that only touches the clearance
#: boundary keeps a free arc there, and where it meets them grown by
#: clearance - CLEARANCE_TOL, the checker's limit. At a clearance within CLEARANCE_TOL of 0,
#: where the distance of a segment that touches an obstacle and of one that
#: crosses it are both 0, the planner and the checker test for entering the
#: obstacle instead: touching is allowed, crossing is not.
CLEARANCE_TOL: float = 1e-6

#: How far inside the clearance (u), beyond CLEARANCE_TOL, the convex hulls
#: that prove whole blocks of circle pairs blocked stay
#: (:func:`planner.graph.clearance_hulls`), and the margin (u) of that proof's
#: comparisons (:func:`planner.graph.discs_blocked`): far above round-off, far
#: below what would change an answer. A pair it cannot prove blocked still
#: gets the exact test.
HULL_MARGIN: float = 1e-5

#: How far (u) the robot may leave the path where its curvature steps (a line
#: meeting an arc, an S-bend): the wheels ramp the curvature over a stretch
#: ``lam`` of arc length, which puts the robot ``dkappa lam^2 / 24`` inside the
#: turn; the drive profile (:func:`planner.profile.joint_windows`) slows the
#: robot at such a joint until the ramp it needs keeps within this. Far below
#: the tracking allowance :data:`TRACKING_TOL`: on the steep part of the speed
#: law (radius 10, d ln v / d rho = 1 per u) every correction back onto the
#: path caps the speed at the turn limit of a tighter turn, so a 0.02 u offset
#: cost a wide-track robot 14 % of an S-bend; 0.0005 u costs it 0.15 %.
JOINT_DEVIATION: float = 0.0005

#: Consecutive segments of a path must meet within this distance (u).
JOIN_TOL: float = 1e-6

#: Headings at a joint must agree within this angle (rad) for G1 continuity.
HEADING_TOL: float = 1e-6

#: Reference lengths in the tests and the paper are quoted to 1e-4; we match
#: them to this (u).
LENGTH_MATCH_TOL: float = 1e-3

#: Two circles (or a point and a circle) whose common tangent would need one to
#: reach into the other by at most this (u) touch: the tangent has length 0 and
#: one point, between the two circles' nearest points and weighted by the radii
#: (:func:`planner.tangents.tangent_segments`): a point stays itself, two equal
#: circles meet half way, and the arcs ending on the circles are at most
#: ``reach * r_other / (r1 + r2)`` from it, within JOIN_TOL. The time refinement
#: widens two corner circles round a short rack end until they touch from inside
#: (radii 13.13 and 13.03 u, centres 0.097 u apart), where the old rule (1e-7 of
#: the discriminant, with a normal of length |d| / |k|) put the point 135 times
#: the reach off the circles. It is also where the refinements' cost ends (no
#: tangent beyond): the constrained refinement of an S-bend squeezed between a
#: disc and a corner stops there, and half of it moves that answer by 2e-5
#: relative between rotations.
TOUCH_TOL: float = JOIN_TOL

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

#: Largest magnitude (u) of any coordinate, clearance or turning radius a
#: scene file may hold (the loader refuses more, in one line). Every
#: tolerance above is absolute, so it must stay well above float64 round-off
#: at the scene's coordinates: the spacing of doubles near 1e7 is 1.9e-9,
#: 50 times below GEOMETRY_TOL and 500 times below CLEARANCE_TOL and
#: JOIN_TOL. At 1e9 the spacing (1.2e-7) passes GEOMETRY_TOL and at 1e10
#: planned paths fail the checker on round-off alone. The tests plan the seed
#: scene translated by 1e6 and by this limit and get the same lengths.
MAX_COORDINATE: float = 1e7

#: Relative tolerance to which the same plan is found again after the scene
#: (and its route) is translated by up to MAX_COORDINATE, rotated by 90
#: degrees or mirrored, for the length objective: its paths are closed-form
#: tangent constructions, so lengths differ only by round-off of the moved
#: coordinates (measured: 1e-13 at 1e6, 2e-12 at 1e7). Segment end points of
#: a shortest path (no waypoints) match to JOIN_TOL. Waypoint circles may
#: slide by a few JOIN_TOL along a flat optimum without changing the length.
PLAN_MATCH_RTOL: float = 1e-9

#: The same for the time objective, whose radii and set-backs come out of a
#: projected L-BFGS (analytic gradients, :mod:`planner.minimize`), stopped when
#: the cost improves by less than 1e-12 relative per iteration or after 300
#: iterations: the optimiser's path,
#: and where it stops, moves with round-off-sized changes of the input
#: (measured with finite-difference gradients: up to 4e-8 relative under a
#: translation by 1e6, 1e-8 under a rotation).
OPTIMUM_MATCH_RTOL: float = 1e-6

#: The planner's direct answer on a floor with a narrow passage may be this
#: much longer (relative) than the best of the brute-force witness's paths
#: (routes forced through a dense row of waypoints across the gap,
#: ``tests/witness.py``). Measured by ``bench/narrow_passage.py``: the worst
#: is +1.0e-4 (clearance 3, radius 10, floor 4: the witness wraps the wall's
#: two end corners on two arcs joined by a 0.6 u line, the planner on one arc
#: touching both), 5 times below this; see docs/guarantees.md.
WITNESS_GAP_RTOL: float = 5e-4

#: Below this curvature (1/u) the protective field sweeps the footprint along
#: a straight line instead of an arc: the arc's radius would exceed 1e12 u, and
#: a straight departs from it by under ``L^2 * k / 2`` = 5e-7 u within L = 1000 u.
STRAIGHT_CURVATURE: float = 1e-12


#: A sensor hit within this distance (u) of a known obstacle's boundary is that
#: obstacle (:func:`planner.sensed.unexplained`); the sensor's noise widens it
#: (three standard deviations are added). Far above the ray caster's round-off,
#: far below any obstacle a robot must plan round.
SENSED_KNOWN_TOL: float = 0.05

#: Sensor hits closer than this (u) to one another belong to one sensed
#: obstacle (:func:`planner.sensed.cluster_indices`; single linkage). The
#: seed floor's 360-beam lidar spaces its hits 0.70 u apart at its 40 u range;
#: the runs widen it to 2.5 beam spacings at the sensor's range.
SENSED_CLUSTER_GAP: float = 2.0

#: How deep (u) a sensed obstacle is assumed behind the surface the sensor
#: saw: each hit's *shadow*, this far beyond it along its beam, is part of the
#: obstacle (:func:`planner.sensed.cluster_obstacle`). Unseen depth is unknown;
#: a robot that drives round sees the rest and its map grows.
SENSED_DEPTH: float = 2.0

#: Radius (u) added round a sensed obstacle too thin to be a polygon (one hit,
#: or hits on a line): it becomes a disc (:func:`planner.sensed.cluster_obstacle`).
SENSED_POINT_RADIUS: float = 0.25

#: A tracked obstacle slower than this (u/s) over its track window is static:
#: it joins the robot's map and is planned round (:func:`planner.sensed.update_tracks`).
#: Walkers go 0.5 u/s and up; a faster one is waited for, not planned round.
SENSED_STATIC_SPEED: float = 0.25

#: Sensed obstacles are planned round grown by this much more (u) than the
#: clearance (:func:`planner.sensed.inflate`), and the path ahead is replanned
#: only when one comes within the clearance itself: as the robot sees more of
#: an obstacle its outline may grow this much before the new path is replanned
#: again. Small against the clearance; above the outline's jitter from scan to scan.
SENSED_MARGIN: float = 1.0
