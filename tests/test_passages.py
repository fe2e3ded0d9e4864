"""Issue 22: narrow passages with turns wider than the clearance, at any rotation.

Each floor class of the issue (an L-corridor with unequal arms, a gap between
two small discs, a disc facing a polygon corner across 2 d and 2 d + 0.1, a
U-turn in a dead-end bay through a waypoint, an oblique door, a zig-zag
corridor 2 d + 3 wide) is planned at many rotations. Exact geometry gives
the same length at every one (to round-off), a path the checker passes, and
never longer than a brute-force witness (:func:`tests.manoeuvres.manoeuvre_witness`:
dense two-arc manoeuvres through the passage, each checked by the
independent checker, computed once and turned with the floor), or the
witness the issue gives. Jittering every coordinate by 1e-6 u changes no
length by more than 1e-6 (relative). Random seeded passages of width 2 d to
2 r + 2 d are held against the waypoint witness of :mod:`tests.witness`.

Before issue 22 the L-corridor gave "no path" at every rotation, the bay
at every rotation off a 15-degree grid, the disc gap detoured by 112 % at
22.5 degrees, and the disc facing a corner across 2 d + 0.1 gave lengths
from 125.7229 to 126.3964 u depending on the rotation.
"""

from __future__ import annotations

import math

import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.generate import NarrowPassageParams, narrow_passage_scene
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.plan import TOPOLOGY_SHORTEST, Planner
from arcpath.planner.scene import Scene
from arcpath.planner.tolerances import OPTIMUM_MATCH_RTOL, PLAN_MATCH_RTOL, WITNESS_GAP_RTOL

from .manoeuvres import (
    Floor,
    Manoeuvre,
    bay_floor,
    disc_corner_floor,
    disc_gap_floor,
    door_floor,
    jitter,
    l_corridor_floor,
    manoeuvre_witness,
    ring_centres,
    turned,
    zigzag_floor,
)
from .witness import waypoint_witness

#: Lengths at different rotations agree to this (relative): the circles are
#: closed form, but where a turn is squeezed the placement comes out of the
#: constrained refinement (SLSQP within the clearance's tolerance), whose
#: answer moves with round-off (measured: 1.1e-7 over 6 rotations of the disc
#: facing a corner across 2 d + 0.1; 0 to 1e-13 on the others).
ROTATION_RTOL = OPTIMUM_MATCH_RTOL

#: Jittering every coordinate by 1e-6 u moves a length by at most this (relative).
JITTER_RTOL = 1e-6


def _turn_path(path: Path, angle: float) -> Path:
    c, s = math.cos(angle), math.sin(angle)

    def t(p):
        return (c * p[0] - s * p[1], s * p[0] + c * p[1])

    segs = [
        Line(t(g.start), t(g.end))
        if isinstance(g, Line)
        else Arc(t(g.center), g.radius, g.start_angle + angle, g.sweep)
        for g in path.segments
    ]
    return Path(tuple(segs))


def _two_arcs(a, qa, oa, b, qb, ob, count=36):
    return [Manoeuvre(ring_centres(a, qa, count), oa), Manoeuvre(ring_centres(b, qb, count), ob)]


#: name -> (floor, witness manoeuvre lists (None: the issue's own witness), rotations)
CASES = {
    "l-corridor": (l_corridor_floor(), None, 24),
    "l-corridor narrow arm": (l_corridor_floor(6.5), None, 8),
    "disc gap": (disc_gap_floor(), [_two_arcs((-4.1, 0), 6, 1.0, (4.1, 0), 6, -1.0)], 16),
    "disc facing a corner at 2d": (disc_corner_floor(0.0), [_two_arcs((0, 0), 7, 1.0, (8.0, 0), 5, -1.0)], 4),
    "disc facing a corner at 2d+0.1": (disc_corner_floor(0.1), [_two_arcs((0, 0), 7, 1.0, (8.1, 0), 5, -1.0)], 4),
    "bay u-turn": (bay_floor(), [_two_arcs((0, 57), 10, -1.0, (13.5, 0), 7, 1.0)], 7),
    "oblique door": (
        door_floor(),
        [
            [Manoeuvre(ring_centres(c, 7, 48), o)]
            for c in ((-4.5, 0), (4.5, 0), (4.5, 4), (-4.5, 4))
            for o in (1.0, -1.0)
        ],
        8,
    ),
}


#: Angles (rad) tried besides the evenly spaced ones: where a floor once
#: failed (the constrained refinement stopped outside its constraints there).
EXTRA_ANGLES = {"disc facing a corner at 2d+0.1": (0.6483185914717801,)}


def _witness(floor: Floor, manoeuvres) -> Path:
    if manoeuvres is None:
        assert floor.witness is not None
        return floor.witness
    best = None
    for mans in manoeuvres:
        w = manoeuvre_witness(floor.scene, floor.route, mans, rounds=3)
        if w.path is not None and (best is None or w.length < best.length):
            best = w
    assert best is not None and best.path is not None, "the witness finds a path"
    return best.path


def _length(scene: Scene, route, objective: str = "length") -> float:
    res = Planner(scene).plan(list(route), objective=objective)  # checked by the planner
    assert check_path(res.path, scene, route).ok
    return res.length


@pytest.mark.parametrize("name", list(CASES))
def test_never_beaten_by_the_witness_at_any_rotation(name):
    """At every rotation (24 for the L-corridor, 4 to 16 for the slower
    floors: the disc gap's 16 include 22.5 degrees, where it detoured by
    112 % before issue 22, the bay's 7 angles off the waypoint ring's old
    15-degree grid, where it had no path) the plan exists, has the same length to ROTATION_RTOL, and is
    no longer than the witness (turned with the floor, checked there again)
    by more than WITNESS_GAP_RTOL."""
    floor, manoeuvres, count = CASES[name]
    witness = _witness(floor, manoeuvres)
    lengths = []
    angles = [2 * math.pi * k / count for k in range(count)] + list(EXTRA_ANGLES.get(name, ()))
    for k, angle in enumerate(angles):
        f = turned(floor, angle)
        w = _turn_path(witness, angle)
        assert check_path(w, f.scene, f.route).ok, (name, k)
        length = _length(f.scene, f.route)
        assert length <= w.length * (1 + WITNESS_GAP_RTOL), (name, k, length, w.length)
        lengths.append(length)
    assert max(lengths) - min(lengths) <= ROTATION_RTOL * min(lengths), (name, lengths)


def test_zigzag_corridor_plans_at_every_rotation():
    """Four bends of 50 and 100 degrees in a corridor 2 d + 3 wide (the
    issue's floor, which exited 3, is not given; this one plans on main too):
    a checked path, the same length at each rotation."""
    floor = zigzag_floor()
    lengths = [_length(f.scene, f.route) for f in (turned(floor, a) for a in (0.0, 0.7))]
    assert max(lengths) - min(lengths) <= ROTATION_RTOL * min(lengths), lengths


@pytest.mark.parametrize("name", ["l-corridor", "disc gap", "bay u-turn"])
def test_jitter_of_a_millionth_keeps_the_length(name):
    """Every obstacle coordinate and route point moved by up to 1e-6 u
    (seeded): the length moves by at most JITTER_RTOL (before issue 22 a
    rounding to 1e-6 could change a route by 39.5 %)."""
    floor = turned(CASES[name][0], 0.37)
    base = _length(floor.scene, floor.route)
    for seed in (1,):
        moved = jitter(floor, 1e-6, seed)
        assert _length(moved.scene, moved.route) == pytest.approx(base, rel=JITTER_RTOL), (name, seed)


def test_time_objectives_fall_back_to_the_length_plan_retimed(monkeypatch):
    """Issue 22 item 4: where the time search finds nothing but the shortest
    route exists, the time plan is that route retimed, never slower than it
    (and drive-time gets one too). The time search is made to fail here."""
    from arcpath.planner import plan as plan_module
    from arcpath.planner.errors import NoPathError

    floor = turned(bay_floor(), 0.3)
    length = Planner(floor.scene).plan(list(floor.route))
    real = plan_module.best_route

    def no_time_route(graph, points, objective, params=None, **kw):
        if objective == "time":
            raise NoPathError("no path found (test)")
        return real(graph, points, objective, params, **kw)

    monkeypatch.setattr(plan_module, "best_route", no_time_route)
    timed = Planner(floor.scene).plan(list(floor.route), objective="time")
    assert timed.topology == TOPOLOGY_SHORTEST
    assert timed.time <= length.time * (1 + PLAN_MATCH_RTOL)
    drive = Planner(floor.scene).plan(list(floor.route), objective="drive-time")
    assert drive.drive_time <= length.drive_time * (1 + PLAN_MATCH_RTOL)


@pytest.mark.parametrize(
    ("seed", "gap"),
    [
        (3, (6.0, 6.001)),  # 2 d: exactly the clearance from both ends
        (5, (25.99, 26.0)),  # 2 r + 2 d
    ],
)
def test_random_passages_from_2d_to_2r_plus_2d(seed, gap):
    """Random tilted walls with one gap (d = 3, r = 10), widths from 2 d to
    2 r + 2 d: never beaten by the waypoint witness, and the same length
    turned by a seeded angle."""
    scene = narrow_passage_scene(NarrowPassageParams(seed, 3.0, 10.0, gap=gap))
    route = (scene.point("S"), scene.point("G"))
    witness = waypoint_witness(scene, route[0], route[1], count=5, polish=2)
    length = _length(scene, route)
    assert math.isfinite(witness.length), scene.name
    assert length <= witness.length * (1 + WITNESS_GAP_RTOL), (scene.name, length, witness.length)
    f = turned(Floor(scene, route), 0.1 + seed)
    assert _length(f.scene, f.route) == pytest.approx(length, rel=ROTATION_RTOL)


#: Issue 22's bay, as filed (turned 0.6 rad): S W E exited 3 for every objective.
ISSUE_BAY = """
bounds=[-150,-150,150,150]
clearance=3.0
min_turn_radius=10.0
points={S=[-2.1744,-49.9527],E=[63.8525,-4.7813],W=[-20.6954,48.8462]}
obstacles=[{name="l",polygon=[[-18.9827,-12.9868],[-2.4760,-1.6939],[-47.6474,64.3329],[-64.1541,53.0401]]},
{name="r",polygon=[[19.8081,13.5514],[36.3148,24.8443],[-8.8566,90.8711],[-25.3633,79.5783]]},
{name="end",polygon=[[-52.8613,36.5334],[2.4362,74.3644],[-8.8566,90.8711],[-64.1541,53.0401]]}]
"""


def test_issue_bay_plans_for_every_objective():
    """The bay as filed: length 215.24 u (the unturned bay's), and the time
    objectives never slower than it (the issue's witness: 269.25 u)."""
    from arcpath.planner.scene_io import parse_scene

    scene = parse_scene(ISSUE_BAY)
    route = [scene.point(n) for n in ("S", "W", "E")]
    length = Planner(scene).plan(route)
    assert length.length == pytest.approx(215.2421, abs=1e-3)
    for objective in ("time", "drive-time"):
        res = Planner(scene).plan(route, objective=objective)
        assert res.time <= length.time * (1 + PLAN_MATCH_RTOL)
