"""The ant colony planner (issue 4): the paper's method on the planner's own graph,
measured against the exact planner."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arcpath.cli import main
from arcpath.planner.aco import AcoParams, aco_path, aco_route
from arcpath.planner.checker import check_path
from arcpath.planner.errors import EXIT_INPUT, EXIT_OK, NoPathError, UnsupportedError
from arcpath.planner.geometry import Arc
from arcpath.planner.plan import Planner
from arcpath.planner.plot import plot_convergence
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.tolerances import LENGTH_MATCH_TOL

from .common import SEED_SCENE, route_points
from .strategies import free_point, random_scene, scene_seeds

SHORTEST_OB = 853.7001
PAPER_OB = 854.3759


def test_default_colony_finds_the_exact_OB_optimum_for_most_seeds(seed, planner):
    lengths = [
        planner.plan(route_points(seed, "OB"), method="aco", aco_params=AcoParams(seed=s)).length for s in range(1, 6)
    ]
    hits = [abs(x - SHORTEST_OB) <= LENGTH_MATCH_TOL for x in lengths]
    assert sum(hits) >= 4, lengths
    # Every run beats the paper's own ant colony result.
    assert all(x < PAPER_OB - 0.5 for x in lengths)


def test_defaults_follow_the_paper():
    p = AcoParams()
    assert (p.ants, p.generations, p.evaporation) == (50, 100, 0.8)
    assert p.beta == 1.0 and AcoParams(heuristic="goal").beta == 5.0
    assert AcoParams(heuristic="goal", beta=2.5).beta == 2.5


def test_a_seed_reproduces_its_run(seed, planner):
    g = planner.graph
    p = AcoParams(seed=7, ants=12, generations=15)
    a = aco_path(g, seed.point("O"), seed.point("C"), p)
    b = aco_path(g, seed.point("O"), seed.point("C"), p)
    assert a.best_per_generation == b.best_per_generation
    assert a.mean_per_generation == b.mean_per_generation
    assert a.chains == b.chains and a.path == b.path
    c = aco_path(g, seed.point("O"), seed.point("C"), AcoParams(seed=8, ants=12, generations=15))
    assert c.mean_per_generation != a.mean_per_generation


def test_the_aco_path_passes_the_checker(seed, planner):
    res = planner.plan(route_points(seed, "OC"), method="aco", aco_params=AcoParams(ants=20, generations=20))
    report = check_path(res.path, seed, res.points)
    assert report.ok, report.findings
    assert report.min_clearance >= seed.clearance - 1e-6
    exact = planner.plan(route_points(seed, "OC"))
    assert res.length >= exact.length - 1e-9


def test_convergence_history_is_consistent(seed, planner):
    r = aco_path(planner.graph, seed.point("O"), seed.point("B"), AcoParams(ants=20, generations=30, seed=3))
    best = np.array(r.best_per_generation)
    assert len(best) == 30 and len(r.mean_per_generation) == 30 and len(r.completed_per_generation) == 30
    assert np.all(np.diff(best[np.isfinite(best)]) <= 0)  # best so far never gets worse
    assert best[-1] == pytest.approx(r.tour_cost)
    assert r.cost == pytest.approx(r.path.length)
    assert np.isfinite(best[r.generation_of_best]) and (
        r.generation_of_best == 0 or best[r.generation_of_best - 1] > best[-1]
    )
    for b, m, n in zip(best, r.mean_per_generation, r.completed_per_generation):
        if n:
            assert m >= b - 1e-9
        else:
            assert math.isnan(m)
    assert r.dead_ends == 20 * 30 - sum(r.completed_per_generation)


def test_json_carries_the_aco_block(seed, planner):
    res = planner.plan(route_points(seed, "OA"), method="aco", aco_params=AcoParams(ants=9, generations=7, seed=4))
    block = json.loads(json.dumps(res.to_json()))["aco"]
    assert len(block["best_per_generation"]) == 7 and len(block["mean_per_generation"]) == 7
    assert (block["generations"], block["ants"], block["seed"]) == (7, 9, 4)
    assert block["cost"] == pytest.approx(res.length)
    assert "aco" not in planner.plan(route_points(seed, "OA")).to_json()


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"ants": 0}, "ants must be an integer >= 1"),
        ({"ants": 2.5}, "ants must be an integer"),
        ({"generations": 0}, "generations must be"),
        ({"evaporation": 0.0}, "evaporation must be in"),
        ({"evaporation": 1.2}, "evaporation must be in"),
        ({"alpha": -1.0}, "alpha must be finite and >= 0"),
        ({"beta": math.inf}, "beta must be finite"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"heuristic": "greedy"}, "heuristic must be one of"),
        ({"p_best": 1.0}, "p_best must be in"),
        ({"max_steps": 0}, "max_steps must be"),
    ],
)
def test_bad_parameters_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        AcoParams(**bad)


def test_one_ant_one_generation_is_still_a_valid_path_or_a_clear_refusal(seed, planner):
    exact = planner.plan(route_points(seed, "OB")).length
    found = 0
    for s in range(10):
        try:
            res = planner.plan(
                route_points(seed, "OB"), method="aco", aco_params=AcoParams(ants=1, generations=1, seed=s)
            )
        except NoPathError as err:
            assert "completed no tour in 1 generations of 1 ants" in str(err)
            continue
        found += 1
        assert res.length >= exact - 1e-9
        assert check_path(res.path, seed, res.points).ok
    assert found >= 1


def test_a_step_cap_too_short_for_any_tour_fails_clearly(seed, planner):
    # O and B are not in sight of each other: no one-step tour exists.
    with pytest.raises(NoPathError, match="completed no tour"):
        aco_path(planner.graph, seed.point("O"), seed.point("B"), AcoParams(ants=5, generations=3, max_steps=1))


def test_walled_off_goal_has_no_path():
    wall = PolygonObstacle("wall", ((40, -1), (60, -1), (60, 101), (40, 101)))
    scene = Scene("wall", (0, 0, 100, 100), 10.0, 10.0, obstacles=(wall,))
    with pytest.raises(NoPathError, match="no collision-free path"):
        Planner(scene).plan([(10, 50), (90, 50)], method="aco")


def test_straight_line_and_repeated_point():
    scene = Scene("empty", (0, 0, 100, 100), 10.0, 10.0)
    pl = Planner(scene)
    res = pl.plan([(0, 0), (30, 40)], method="aco", aco_params=AcoParams(ants=2, generations=2))
    assert res.length == pytest.approx(50.0) and len(res.path.segments) == 1
    same = pl.plan([(5, 5), (5, 5)], method="aco", aco_params=AcoParams(ants=2, generations=3))
    assert same.length == 0.0 and same.aco.to_json()["best_per_generation"] == [0.0] * 3


def test_unknown_method_is_refused(seed, planner):
    with pytest.raises(UnsupportedError, match="unknown method 'ga'"):
        planner.plan(route_points(seed, "OA"), method="ga")


def test_multi_point_tour_with_the_goal_heuristic_finds_the_exact_tour(seed, planner):
    exact = planner.plan(route_points(seed, "OABCO"))
    res = planner.plan(route_points(seed, "OABCO"), method="aco", aco_params=AcoParams(heuristic="goal", seed=1))
    assert check_path(res.path, seed, res.points).ok
    assert res.length == pytest.approx(exact.length, abs=LENGTH_MATCH_TOL)


@pytest.mark.parametrize("colony_seed", [3, 11])
def test_tours_never_loop_a_waypoint_circle(seed, planner, colony_seed):
    # Seed 3 once drove 6.82 rad round C's circle (an ant's arc in plus its arc
    # out), seed 11's refinement closed such an arc into a full turn; no path
    # may sweep a full turn, and the checker says so.
    res = planner.plan(route_points(seed, "OABCO"), method="aco", aco_params=AcoParams(seed=colony_seed), check=False)
    report = check_path(res.path, seed, res.points)
    assert report.ok, report.findings
    assert all(abs(s.sweep) < 2 * math.pi for s in res.path.segments if isinstance(s, Arc))


def test_multi_point_tour_with_a_small_colony_is_valid(seed, planner):
    res = planner.plan(route_points(seed, "OAB"), method="aco", aco_params=AcoParams(ants=10, generations=10))
    assert check_path(res.path, seed, res.points).ok
    legs = planner.plan(route_points(seed, "OA")).length + planner.plan(route_points(seed, "AB")).length
    assert res.length >= legs - 1e-9


def test_time_objective(seed, planner):
    exact = planner.plan(route_points(seed, "OA"), objective="time")
    res = planner.plan(
        route_points(seed, "OA"), objective="time", method="aco", aco_params=AcoParams(ants=20, generations=20)
    )
    assert check_path(res.path, seed, res.points).ok
    assert res.time >= exact.time - 1e-6
    assert res.aco.cost == pytest.approx(res.time, rel=1e-9)


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(seed=scene_seeds, n=st.integers(1, 8), heuristic=st.sampled_from(["step", "goal"]), ants=st.integers(1, 6))
def test_aco_is_never_shorter_than_exact(seed, n, heuristic, ants):
    scene = random_scene(seed, n)
    rng = np.random.default_rng(seed + 1)
    a, b = free_point(scene, rng), free_point(scene, rng)
    if a is None or b is None:
        return
    pl = Planner(scene)
    try:
        exact = pl.plan([a, b])
    except NoPathError:
        with pytest.raises(NoPathError):
            pl.plan([a, b], method="aco", aco_params=AcoParams(ants=ants, generations=3))
        return
    try:
        res = pl.plan(
            [a, b], method="aco", aco_params=AcoParams(ants=ants, generations=4, seed=seed % 1000, heuristic=heuristic)
        )
    except NoPathError as err:  # every ant of a tiny colony hit a dead end
        assert "completed no tour" in str(err)
        return
    assert res.length >= exact.length - 1e-9
    assert check_path(res.path, scene, [a, b]).ok


def test_cli_aco_prints_json_and_writes_both_figures(tmp_path, capsys):
    out = tmp_path / "ob.png"
    rc = main(
        [
            "plan",
            "--scene",
            str(SEED_SCENE),
            "--route",
            "O",
            "B",
            "--method",
            "aco",
            "--ants",
            "10",
            "--generations",
            "6",
            "--seed",
            "3",
            "--json",
            "--plot",
            str(out),
        ]
    )
    assert rc == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    assert data["aco"]["generations"] == 6 and data["aco"]["ants"] == 10 and data["aco"]["seed"] == 3
    assert len(data["aco"]["best_per_generation"]) == 6
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "ob-convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_table_names_the_convergence_figure(tmp_path, capsys):
    out = tmp_path / "oa.png"
    rc = main(["plan", "--route", "O", "A", "--method", "aco", "--ants", "5", "--generations", "3", "--plot", str(out)])
    assert rc == EXIT_OK
    text = capsys.readouterr().out
    assert "ant colony: 5 ants x 3 generations, seed 1" in text
    assert f"convergence figure written to {tmp_path / 'oa-convergence.png'}" in text


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--method", "aco", "--ants", "0"], "invalid ant colony parameter: ants must be an integer >= 1, got 0"),
        (["--method", "aco", "--evaporation", "1.5"], "evaporation must be in (0, 1], got 1.5"),
        (["--method", "aco", "--seed", "-3"], "seed must be an integer >= 0"),
        (["--ants", "10"], "--ants applies to --method aco only"),
        (["--method", "aco", "--ants", "many"], "invalid int value"),
    ],
)
def test_cli_bad_aco_options_are_one_line_exit_2(argv, message, capsys):
    rc = _run_cli(["plan", "--route", "O", "B", *argv])
    err = capsys.readouterr().err
    assert rc == EXIT_INPUT
    assert message in err and len(err.strip().splitlines()) == 1


def _run_cli(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse errors exit from inside
        return exc.code


def test_plot_convergence_handles_generations_without_tours(tmp_path):
    out = tmp_path / "c.png"
    plot_convergence([None, 12.0, 10.0], [None, 20.0, float("nan")], str(out), reference=9.5)
    assert out.stat().st_size > 0


def test_route_params_reach_the_colony(seed, planner):
    # The colony uses the exact planner's waypoint rings: the waypoint is passed on an arc.
    r = aco_route(planner.graph, route_points(seed, "OAB"), "length", AcoParams(ants=10, generations=5))
    assert check_path(r.path, seed, route_points(seed, "OAB")).ok
    assert len(r.chains) == 2
