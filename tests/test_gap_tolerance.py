"""Issue 22, item 6: one tolerance decides a gap for straight and curved routes.

A gap ``g`` between two corners (or a disc and a corner) a hair narrower than
``2 d`` is open to a straight route through its middle, which passes both
ends at ``g / 2``: the checker allows ``d - CLEARANCE_TOL``, so it plans down
to ``g = 2 (d - CLEARANCE_TOL)``. A route that bends through the same gap
(min turn radius = d) wrapped one end on a circle centred on it, passing the
other at ``g - d``, and planned only down to ``2 d - CLEARANCE_TOL``: at
``2 d - 1e-6`` the straight route planned and the curved one exited 3. The
planner now wraps the end on a circle set back by ``d - g / 2`` that passes
both ends at ``g / 2`` (:func:`planner.graph.squeezed_circles`), so both are
decided by ``g / 2 >= d - CLEARANCE_TOL``.

Widths ``2 d + k CLEARANCE_TOL / 4`` for k = -12 .. 4, at three rotations:
both plan for k >= -7 and exit 3 for k <= -9. At k = -8 both ends are
exactly at the checker's limit: round-off decides the straight route there,
and the curved circle is built only GEOMETRY_TOL inside it (so that
round-off never puts its arc a hair inside the limit), so k = -8 is left out.
"""

from __future__ import annotations

import math

import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.errors import EXIT_NO_PATH, NoPathError
from arcpath.planner.plan import Planner
from arcpath.planner.tolerances import CLEARANCE_TOL

from .manoeuvres import tip_gap_floor, turned

D = 3.0
#: The lattice point on the checker's limit, left out (see the module docstring).
EDGE = -8
ANGLES = (0.0, 0.7, 2.3)


def _plans(floor) -> bool:
    try:
        res = Planner(floor.scene).plan(list(floor.route))
    except NoPathError as err:
        assert err.exit_code == EXIT_NO_PATH
        return False
    assert check_path(res.path, floor.scene, floor.route).ok
    return True


@pytest.mark.parametrize(("radius", "angles"), [(D, ANGLES), (10.0, (0.7,))], ids=["r=d", "r=10"])
@pytest.mark.parametrize("disc", [False, True], ids=["corner-corner", "disc-corner"])
@pytest.mark.parametrize("wrap", ["none", "left", "right"], ids=["straight", "bend-left", "bend-right"])
def test_one_threshold_decides_straight_and_curved_routes(disc, wrap, radius, angles):
    """Plans exactly when g >= 2 (d - CLEARANCE_TOL) (k >= -7 here), exit 3
    below it (k <= -9), straight or bending round either end, at each angle;
    with turns of radius d and wider (r = 10, where a bending route planned
    only from k = -4 or -3 before, depending on the rotation)."""
    for angle in angles:
        got = {}
        for k in range(-12, 5):
            if k == EDGE:
                continue
            gap = 2 * D + k * CLEARANCE_TOL / 4
            got[k] = _plans(turned(tip_gap_floor(gap, disc, wrap, radius), angle))
        want = {k: k > EDGE for k in got}
        assert got == want, (disc, wrap, radius, angle, [k for k in got if got[k] != want[k]])


@pytest.mark.parametrize("disc", [False, True], ids=["corner-corner", "disc-corner"])
def test_the_curved_route_bends_through_the_gap(disc):
    """The bending routes really turn in the gap: at 2 d - 1.5 CLEARANCE_TOL
    their paths hold an arc and pass both ends at the gap's half (to 1e-9)."""
    gap = 2 * D - 1.5 * CLEARANCE_TOL
    for wrap in ("left", "right"):
        floor = turned(tip_gap_floor(gap, disc, wrap), 0.7)
        res = Planner(floor.scene).plan(list(floor.route))
        report = check_path(res.path, floor.scene, floor.route)
        assert report.ok
        assert res.length > math.dist(*floor.route) + 1.0, (disc, wrap, res.length)
        assert report.min_clearance == pytest.approx(gap / 2, abs=1e-9), (disc, wrap, report.min_clearance)
