"""Random walkers (sim/walkers.py) and the Monte Carlo with them (``simulate --walkers N --runs K``).

The routes are checked against shapely, an independent witness of the
closed-form distances the generator uses.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon

from arcpath.montecarlo import run_seeds, walker_cases, walker_figures, walker_lines
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene, SensorParams
from arcpath.sim.walkers import WalkerParams, random_walkers, segment_clearance, walker_scene

from .common import run_arcpath, seed_scene, strict_json


def _shape(ob):
    if isinstance(ob, PolygonObstacle):
        return ShapelyPolygon(ob.vertices), 0.0
    assert isinstance(ob, CircleObstacle)
    return ShapelyPoint(ob.center), ob.radius


def _witness_clearance(scene: Scene, a, b) -> float:
    """Least distance (u) from the segment to the obstacles, by shapely."""
    line = LineString([a, b]) if a != b else ShapelyPoint(a)
    best = math.inf
    for ob in scene.obstacles:
        shape, r = _shape(ob)
        best = min(best, max(shape.distance(line) - r, 0.0))
    return best


FLOORS = {
    "seed": seed_scene(),
    "random-60": random_scene(RandomSceneParams(obstacles=60, seed=3)),
}


@pytest.mark.parametrize("floor", sorted(FLOORS))
def test_routes_keep_clear_of_obstacles_and_of_the_robot(floor):
    scene = FLOORS[floor]
    keep = [p for _, p in scene.points][:2]
    params = WalkerParams(6, radius=3.0, margin=1.0, keep_clear=10.0)
    xmin, ymin, xmax, ymax = scene.bounds
    legs = 0
    for seed in range(8):
        for w in random_walkers(scene, WalkerParams(**{**_fields(params), "seed": seed}), keep):
            assert len(w.path) == params.points and w.repeat == "pingpong" and w.radius == 3.0
            route = LineString(w.path)
            for x, y in w.path:
                assert xmin + 3.0 <= x <= xmax - 3.0 and ymin + 3.0 <= y <= ymax - 3.0
            for a, b in zip(w.path, w.path[1:]):
                legs += 1
                assert _witness_clearance(scene, a, b) >= 3.0 + 1.0 - 1e-9
            for p in keep:
                assert ShapelyPoint(p).distance(route) >= 3.0 + 10.0 - 1e-9
    assert legs == 8 * 6 * 2


def _fields(params: WalkerParams) -> dict:
    return {k: getattr(params, k) for k in WalkerParams.__dataclass_fields__}


def test_walkers_are_the_same_for_a_seed_and_differ_across_seeds():
    scene = seed_scene()
    keep = [scene.point("O"), scene.point("A")]
    a = random_walkers(scene, WalkerParams(5, seed=7), keep)
    b = random_walkers(scene, WalkerParams(5, seed=7), keep)
    assert a == b and len(a) == 5
    assert [w.name for w in a] == [f"walker {k}" for k in range(1, 6)]
    others = [random_walkers(scene, WalkerParams(5, seed=s), keep) for s in range(8, 14)]
    starts = {w.path[0] for walkers in [a, *others] for w in walkers}
    assert len(starts) == 7 * 5  # no two routes start alike
    # the first walker of a larger draw is the first walker of a smaller one: each is drawn in turn
    assert random_walkers(scene, WalkerParams(6, seed=7), keep)[:5] == a


def test_speeds_are_uniform_in_range():
    scene = seed_scene()
    speeds = np.array([w.speed for s in range(40) for w in random_walkers(scene, WalkerParams(5, seed=s))])
    assert speeds.min() >= 0.5 and speeds.max() <= 1.5
    # uniform over the range: its quarters each hold about a quarter of 200 draws
    counts, _ = np.histogram(speeds, bins=4, range=(0.5, 1.5))
    assert counts.min() >= 30, counts
    lo = random_walkers(scene, WalkerParams(3, seed=1, speed_range=(0.8, 0.8)))
    assert all(w.speed == 0.8 for w in lo)


def test_segment_clearance_matches_shapely_on_random_segments():
    scene = FLOORS["random-60"]
    rng = np.random.default_rng(5)
    xmin, ymin, xmax, ymax = scene.bounds
    zero = 0
    for _ in range(300):
        a = (float(rng.uniform(xmin, xmax)), float(rng.uniform(ymin, ymax)))
        b = (a[0] + float(rng.normal(0, 40)), a[1] + float(rng.normal(0, 40)))
        mine = segment_clearance(scene, a, b)
        witness = _witness_clearance(scene, a, b)
        assert mine == pytest.approx(witness, abs=1e-9)
        zero += mine == 0.0
    assert 20 < zero < 280  # both sides of the question were asked
    # a segment inside a polygon meets it (distance 0), though it crosses no edge
    inside = PolygonObstacle("box", ((0, 0), (10, 0), (10, 10), (0, 10)))
    box = Scene("box", (0, 0, 50, 50), 1.0, 1.0, obstacles=(inside,))
    assert segment_clearance(box, (2, 2), (8, 3)) == 0.0
    assert segment_clearance(box, (12, -5), (12, 20)) == pytest.approx(2.0)


def test_a_floor_too_crowded_for_walkers_says_so():
    scene = Scene(
        "full",
        (0, 0, 40, 40),
        1.0,
        1.0,
        obstacles=(PolygonObstacle("slab", ((0, 0), (40, 0), (40, 36), (0, 36))),),
    )
    with pytest.raises(ValueError, match="too crowded") as err:
        random_walkers(scene, WalkerParams(1, radius=3.0))
    assert "\n" not in str(err.value)
    assert random_walkers(scene, WalkerParams(0)) == ()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"count": -1}, "count must be an integer >= 0"),
        ({"count": 1.5}, "count must be an integer"),
        ({"count": 1, "radius": 0.0}, "radius must be finite and > 0"),
        ({"count": 1, "speed_range": (1.5, 0.5)}, "speed_range"),
        ({"count": 1, "points": 1}, "points must be an integer >= 2"),
        ({"count": 1, "margin": -1.0}, "margin must be finite and >= 0"),
    ],
)
def test_walker_params_checks(kwargs, message):
    with pytest.raises(ValueError, match=message):
        WalkerParams(**kwargs)


def test_walker_scene_gives_a_blind_robot_the_default_sensor():
    scene = seed_scene()
    assert scene.sensor is None
    with_walkers = walker_scene(scene, WalkerParams(2, seed=1))
    assert with_walkers.sensor == SensorParams() and len(with_walkers.movers) == 2
    own = scene.with_changes(sensor=SensorParams(beams=90))
    assert walker_scene(own, WalkerParams(2, seed=1)).sensor == SensorParams(beams=90)


def test_walker_cases_carry_a_baseline_and_their_seeds():
    cases = walker_cases("scene.toml", ["O", "A"], 4, 3, 1, scene_text="x")
    assert [c.id for c in cases] == ["baseline", "run 1", "run 2", "run 3"]
    assert cases[0].walker_params == WalkerParams(0, seed=run_seeds(1, 3)[0])
    assert [c.walker_params.seed for c in cases[1:]] == run_seeds(1, 3)
    assert all(c.walker_params.count == 4 for c in cases[1:])
    assert len({hash(c) for c in cases}) == 4


def _row(clean=True, reached=True, sim_time=20.0, **online):
    base = {"min_mover_gap": 2.0, "mover_contacts": 0, "contacts_at_rest": 0, "stops": 0, "replan_ms": []}
    return {
        "status": "ok",
        "clean": clean,
        "reached_goal": reached,
        "sim_time": sim_time,
        "collisions": 0,
        "online": {**base, **online},
    }


def test_walker_figures_pool_the_runs():
    rows = [
        _row(sim_time=21.0, min_mover_gap=1.5, replans=2, replan_ms=[10.0, 30.0], stops=1),
        _row(clean=False, sim_time=25.0, min_mover_gap=-0.25, mover_contacts=2, replans=0, replan_ms=[20.0]),
        _row(sim_time=20.0, contacts_at_rest=1, min_mover_gap=None),
        {"status": "error", "error_type": "NoPathError", "error": "no path"},
    ]
    fig = walker_figures(rows, _row(sim_time=20.0))
    assert fig["runs"] == 4 and fig["clean"] == 0.5 and fig["errors"] == 1
    assert fig["mover_contacts"] == 2 and fig["runs_with_mover_contacts"] == 1 and fig["contacts_at_rest"] == 1
    assert fig["min_mover_gap"]["worst"] == -0.25
    assert fig["replans"] == 2  # new paths; the latency counts every planning, the failed one too
    assert fig["replan_ms"] == {"p50": 20.0, "p99": pytest.approx(29.8), "max": 30.0}
    assert fig["time_lost"]["median"] == pytest.approx(1.0) and fig["time_lost"]["max"] == pytest.approx(5.0)
    assert fig["time_lost"]["baseline"] == 20.0 and fig["stops"] == 1
    text = "\n".join(walker_lines(fig))
    assert fig["replan_attempts"] == 3 and "replans: 2 new paths of 3 plannings" in text
    assert "clean: 2 (50.0 %)" in text and "-0.250 u" in text and "p99 29.8 ms" in text
    # no replans and no baseline: the figures say n/a, not 0
    none = walker_figures([_row()], {"status": "error"})
    assert none["replan_ms"] == {"p50": None, "p99": None, "max": None} and none["time_lost"]["median"] is None
    assert "latency p50 n/a" in "\n".join(walker_lines(none))


def test_simulate_walkers_runs_a_seeded_monte_carlo():
    argv = ["simulate", "--route", "O", "60,20", "--walkers", "2", "--runs", "3", "--seed", "1", "--workers", "1"]
    rc, out, _ = run_arcpath([*argv, "--json"])
    fig = strict_json(out)
    assert set(fig) >= {
        "walkers",
        "runs",
        "clean",
        "mover_contacts",
        "contacts_at_rest",
        "min_mover_gap",
        "replan_ms",
        "time_lost",
        "sensor",
    }
    assert fig["walkers"] == 2 and fig["runs"] == 3 and fig["errors"] == 0
    assert fig["sensor"].startswith("default")
    assert 0.0 <= fig["clean"] <= 1.0 and rc == (0 if fig["clean"] == 1.0 else 4)
    assert fig["min_mover_gap"]["worst"] > 0.0  # walkers keep clear of the start and the goal
    assert set(fig["replan_ms"]) == {"p50", "p99", "max"}
    lost = fig["time_lost"]
    assert 5.0 < lost["baseline"] < 30.0 and lost["median"] >= -0.5 and lost["max"] < 60.0
    rc2, out2, _ = run_arcpath([*argv, "--json"])
    assert (rc2, json.loads(out2)) == (rc, fig)  # reproducible
    rc3, text, _ = run_arcpath(argv)
    assert rc3 == rc and "2 walkers" in text and "clean: " in text and "time lost" in text


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--walkers", "-1", "--runs", "2"], "--walkers: -1: must be >= 0"),
        (["--walkers", "two", "--runs", "2"], "--walkers: two: not a whole number"),
        (["--walkers", "400", "--runs", "2", "--rrd", "x.rrd"], "records nothing"),
    ],
)
def test_bad_walker_flags_are_one_line_errors(extra, message):
    rc, out, err = run_arcpath(["simulate", "--route", "O", "60,20", *extra])
    assert rc == 2 and message in err and err.count("\n") == 1 and out == ""


def test_a_floor_too_crowded_for_the_walkers_is_exit_2(tmp_path):
    scene = tmp_path / "full.toml"
    scene.write_text(
        # a corridor 10 u wide and 30 long: no point 13 u (radius + keep_clear) from both ends
        'name = "full"\nbounds = [0, 0, 30, 10]\nclearance = 3\nmin_turn_radius = 3\n[points]\nA = [5, 5]\nB = [25, 5]\n'
    )
    rc, _, err = run_arcpath(["simulate", "--scene", str(scene), "--route", "A", "B", "--walkers", "3", "--runs", "2"])
    assert rc == 2 and "too crowded" in err and err.count("\n") == 1


def test_bench_online_prints_the_goal_figures(capsys, tmp_path):
    import sys

    from .common import REPO

    sys.path.insert(0, str(REPO / "bench"))
    from online import main

    out = tmp_path / "online.json"
    assert main(["--runs", "2", "--walkers", "2", "--route", "O", "60,20", "--workers", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "goal >= 99 % clean: " in text and "goal zero contacts while moving: " in text
    assert "goal replan p99 < 50 ms" in text
    fig = strict_json(out.read_text())
    assert fig["runs"] == 2 and fig["walkers"] == 2 and fig["route"] == ["O", "60,20"]


def test_run_23_waits_for_its_walker_on_the_turn_and_reaches_the_goal():
    """Run 23 of ``bench/online.py --runs 40`` (master seed 1): the robot yields
    at each scan to a walker at the seed floor's radius-10 turn. Its held
    command once looked like wheel slip to the controller, which then crawled
    round the turn at the slip law's 0.56 u/s and stalled 5 s behind the plan
    (the time held was counted, the crawl was not)."""
    from arcpath import plan
    from arcpath.sim.run import simulate

    base = seed_scene()
    route = plan(base, ["O", "A"])
    seed = run_seeds(1, 40)[22]
    scene = walker_scene(base, WalkerParams(5, seed=seed), (base.point("O"), base.point("A")))
    r = simulate(scene, route.path)
    assert r.reached_goal and r.clean, (r.end_reason, r.end_detail)
    o = r.online
    assert o is not None and o.mover_contacts == 0 and o.stops >= 10  # it did wait, again and again


def test_run_33_a_walker_that_stands_by_the_robot_is_waited_for_not_mapped():
    """Run 33 of ``bench/online.py --runs 40`` (master seed 1): a walker stood
    within the clearance of the robot, its track turned static and joined the
    map round the robot, which then had no free space to plan from and ended
    blocked after its 30 s of patience. Taken for a mover, it is waited for."""
    from arcpath import plan
    from arcpath.sim.run import simulate

    base = seed_scene()
    route = plan(base, ["O", "A"])
    seed = run_seeds(1, 40)[32]
    scene = walker_scene(base, WalkerParams(5, seed=seed), (base.point("O"), base.point("A")))
    r = simulate(scene, route.path)
    assert r.reached_goal and r.clean, (r.end_reason, r.end_detail)
    o = r.online
    assert o is not None and not o.blocked and o.mover_contacts == 0 and o.min_mover_gap > 0.0
