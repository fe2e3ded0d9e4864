"""Seeded disturbances (sim/disturb.py), the slip-aware speed limit and the Monte Carlo.

* ``--disturb`` text parses to exactly the numbers it says, or one line.
* Each disturbance does what it says, against closed forms: slip scales
  each wheel by a factor in [1 - slip, 1]; a push changes the body's
  momentum by the impulse, square to its heading; pose noise has the
  stated spread. The monitors judge the true state, not the noisy one.
* The same seed gives the same run; another seed another run.
* ``slip_radius`` is the radius the kinematics give for a slipping inner wheel.
* ``arcpath simulate --runs`` goes through the sweep's executor and reports
  the figures the issue names, in JSON as well.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from arcpath.controllers import PursuitParams
from arcpath.controllers.drive import body_speeds, wheel_speeds
from arcpath.controllers.speed_profile import slip_radius
from arcpath.montecarlo import monte_carlo_cases, robustness, run_seeds
from arcpath.planner.scene import Scene
from arcpath.planner.speed import SpeedLaw
from arcpath.sim import Disturbance, RobotParams, simulate
from arcpath.sim.disturb import Disturber, parse_disturbance
from arcpath.sim.types import END_GOAL, END_ROLLOVER
from arcpath.sim.world import World

from .common import build_path, run_arcpath

FLOOR = (-1000.0, -1000.0, 1000.0, 1000.0)
EMPTY = Scene("empty", FLOOR, 10.0, 10.0)


def _one_arc():
    return build_path((0.0, 0.0), 0.0, [("line", 60.0), ("arc", 10.0, math.pi / 2), ("line", 40.0)])


# --------------------------------------------------------------------------- parsing


def test_the_issue_spec_parses_to_its_numbers():
    d = parse_disturbance("slip=0.05,push=50@0.2,pose=0.05/0.5deg", seed=7)
    assert (d.slip, d.push, d.push_rate, d.pose_sigma, d.seed) == (0.05, 50.0, 0.2, 0.05, 7)
    assert d.heading_sigma == pytest.approx(math.radians(0.5), rel=1e-15)
    assert d.spec() == "slip=0.05,push=50@0.2,pose=0.05/0.5deg"
    assert parse_disturbance(d.spec(), seed=7) == d
    assert parse_disturbance("pose=0.1/0.01") == Disturbance(pose_sigma=0.1, heading_sigma=0.01)
    assert parse_disturbance("none") == Disturbance() and not Disturbance().active
    assert parse_disturbance("slip=0.05, hold=2").slip_hold == 2.0


@pytest.mark.parametrize(
    "text, message",
    [
        ("slip", "expected key=value"),
        ("slip=lots", "slip: expected a number"),
        ("slip=1.5", "Disturbance.slip must be finite and >= 0.0 and <= 0.95"),
        ("push=50", "expected SIZE@RATE"),
        ("push=50@-1", "Disturbance.push_rate must be finite and >= 0.0"),
        ("pose=0.05/nan", "heading sigma: expected a finite number"),
        ("wind=3", "unknown disturbance 'wind'"),
        ("slip=0.1,slip=0.2", "given twice"),
    ],
)
def test_bad_specs_are_refused_in_one_line(text, message):
    with pytest.raises(ValueError, match=message) as err:
        parse_disturbance(text)
    assert "\n" not in str(err.value)


def test_a_bad_spec_is_exit_2_from_the_cli():
    rc, out, err = run_arcpath(["simulate", "--route", "O", "A", "--disturb", "slip=2", "--runs", "2"])
    assert rc == 2 and out == "" and "slip must be finite and >= 0.0 and <= 0.95" in err


@pytest.mark.parametrize("runs", [[], ["--runs", "2", "--workers", "1"]])
def test_more_slip_than_the_turn_limits_allow_for_is_exit_2_naming_the_limit(runs):
    """slip=0.6 parsed (the disturbance allows up to 0.95) and then crashed with a
    traceback (PursuitParams.slip_margin <= 0.5), or with --runs every run 'did not
    run' without a reason; now refused up front, in one line naming the limit."""
    from arcpath.controllers.params import MAX_SLIP_MARGIN

    args = ["simulate", "--route", "O", "A", "--no-rrd", "--disturb", "slip=0.6", *runs]
    rc, out, err = run_arcpath(args)
    assert rc == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert f"above {MAX_SLIP_MARGIN:g}" in err and "slip 0.6" in err
    # the limit itself is allowed for; a hair above is not; without the turn limits there is nothing to allow for
    from arcpath.planner.errors import UnsupportedError
    from arcpath.sim.run import expected_slip

    assert expected_slip(PursuitParams(), Disturbance(slip=MAX_SLIP_MARGIN)) == MAX_SLIP_MARGIN
    with pytest.raises(UnsupportedError):
        expected_slip(PursuitParams(), Disturbance(slip=MAX_SLIP_MARGIN + 1e-9))
    assert expected_slip(PursuitParams(limit_turn_speed=False), Disturbance(slip=0.9)) == 0.0


def test_runs_that_did_not_run_say_why():
    """A Monte Carlo row that did not run carries its reason into the figures and the printed line."""
    from arcpath.montecarlo import robustness_lines
    from arcpath.scenes import bundled_scene_path
    from arcpath.sweep import run_case

    seed = bundled_scene_path()
    cases = monte_carlo_cases(str(seed), ["O", "30,20"], Disturbance(slip=0.7), 2, 1, scene_text=seed.read_text())
    rows = [run_case(c) for c in cases]
    assert [r["status"] for r in rows] == ["error", "error"]
    fig = robustness(rows)
    assert fig["errors"] == 2 and len(fig["error_reasons"]) == 1 and fig["error_reasons"][0][1] == 2
    line = next(x for x in robustness_lines(fig) if "did not run" in x)
    assert "2 x UnsupportedError: wheel slip 0.7 is above 0.5" in line
    # a row without a recorded reason says so rather than nothing
    bare = robustness([{"status": "crash"}])
    assert bare["error_reasons"] == [["error: no reason recorded", 1]]


# --------------------------------------------------------------------------- each effect


def test_slip_scales_each_wheel_by_its_own_factor_held_for_a_while():
    dist = Disturber(Disturbance(slip=0.2, slip_hold=0.5, seed=3))
    t = np.arange(0.0, 60.0, 1.0 / 60.0)
    factors = np.array([dist.wheels(float(ti), 2.0, 3.0) for ti in t]) / (2.0, 3.0)
    assert factors.min() >= 0.8 and factors.max() <= 1.0
    assert factors.min() < 0.81 and factors.max() > 0.99  # the whole range is used
    left, right = factors[:, 0], factors[:, 1]
    assert not np.array_equal(left, right)  # the wheels slip independently
    # Held for a random time of mean 0.5 s: about 120 changes per wheel in 60 s.
    changes = int(np.count_nonzero(np.diff(left)))
    assert 80 <= changes <= 160
    assert left.mean() == pytest.approx(0.9, abs=0.01)  # uniform in [0.8, 1]


def test_a_push_changes_the_momentum_by_the_impulse_square_to_the_heading():
    world = World(EMPTY, RobotParams(), (0.0, 0.0, 0.3))
    dist = Disturber(Disturbance(push=50.0, push_rate=1e9, seed=1))  # a push on every step
    body = world.body
    dist.before_step(body, 1.0 / 240.0)
    vx, vy = body.velocity
    assert dist.pushes == 1
    assert math.hypot(vx, vy) * body.mass == pytest.approx(50.0, rel=1e-12)
    assert vx * math.cos(0.3) + vy * math.sin(0.3) == pytest.approx(0.0, abs=1e-12)  # lateral


def test_pushes_arrive_at_their_rate():
    dist = Disturber(Disturbance(push=1.0, push_rate=0.2, seed=5))
    world = World(EMPTY, RobotParams(), (0.0, 0.0, 0.0))
    dt = 1.0 / 240.0
    for _ in range(240 * 500):  # 500 s
        dist.before_step(world.body, dt)
    assert 70 <= dist.pushes <= 130  # Poisson, mean 100, sd 10


def test_pose_noise_has_its_spread_and_the_monitors_see_the_truth():
    d = Disturbance(pose_sigma=0.05, heading_sigma=math.radians(0.5), seed=2)
    dist = Disturber(d)
    seen = np.array([dist.observe(10.0, 20.0, 1.0) for _ in range(4000)])
    assert seen.mean(axis=0) == pytest.approx([10.0, 20.0, 1.0], abs=0.005)
    assert seen.std(axis=0) == pytest.approx([0.05, 0.05, math.radians(0.5)], rel=0.05)
    # A run with 10x that noise: the controller wobbles, but the trace is the
    # body's own state, which moves smoothly (the noise would be a ~0.5 u jitter).
    r = simulate(EMPTY, _one_arc(), disturbance=Disturbance(pose_sigma=0.5, seed=2))
    step = np.hypot(np.diff(r.trace.x), np.diff(r.trace.y))
    assert step.max() < 5.0 / 240.0 * 1.01  # never faster than v0 between steps
    assert r.max_tracking_error < 1.0


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    d = parse_disturbance("slip=0.05,push=5@0.5,pose=0.05/0.5deg", seed=11)
    a = simulate(EMPTY, _one_arc(), disturbance=d)
    b = simulate(EMPTY, _one_arc(), disturbance=d)
    c = simulate(EMPTY, _one_arc(), disturbance=d.with_seed(12))
    assert np.array_equal(a.trace.x, b.trace.x) and np.array_equal(a.trace.y, b.trace.y)
    assert not np.array_equal(a.trace.x[: len(c.trace)], c.trace.x[: len(a.trace)])
    undisturbed = simulate(EMPTY, _one_arc())
    assert np.array_equal(simulate(EMPTY, _one_arc(), disturbance=Disturbance()).trace.x, undisturbed.trace.x)


# --------------------------------------------------------------------------- slip and the speed law


@pytest.mark.parametrize("radius", [10.0, 13.0, 30.0])
@pytest.mark.parametrize("slip", [0.01, 0.05, 0.2])
def test_slip_radius_is_what_the_kinematics_give(radius, slip):
    b = 4.0
    vl, vr = wheel_speeds(2.0, 2.0 / radius, b, 100.0)  # a left turn: the left wheel is inside
    v, omega = body_speeds(vl * (1.0 - slip), vr, b)
    assert slip_radius(radius, slip, b) == pytest.approx(v / omega, rel=1e-12)
    assert slip_radius(radius, 0.0, b) == radius


def test_five_percent_slip_rolls_a_trusting_controller_over_and_not_the_slip_aware_one():
    """On a radius-10 arc v(rho) falls 2.5 u/s per u of radius: 5 % slip of
    the inner wheel turns it at 8.91, where the limit is 0.56 u/s. (The
    default controller detects the slip and is clean: tests/test_slip_detect.py.)"""
    law = SpeedLaw()
    assert float(law.turn_limit(slip_radius(10.0, 0.05, 4.0))) == pytest.approx(0.5638, abs=1e-4)
    d = Disturbance(slip=0.05, seed=4)
    plain = simulate(EMPTY, _one_arc(), pursuit=PursuitParams(slip_allowance=0.0), disturbance=d)
    aware = simulate(EMPTY, _one_arc(), pursuit=PursuitParams(slip_margin=0.05), disturbance=d)
    assert plain.end_reason == END_ROLLOVER
    assert aware.end_reason == END_GOAL and aware.clean
    assert aware.time > plain.planned_time  # the price: slower through the turn


# --------------------------------------------------------------------------- the Monte Carlo


def test_run_seeds_are_reproducible_and_distinct():
    assert run_seeds(1, 50) == run_seeds(1, 50)
    assert len(set(run_seeds(1, 50))) == 50
    assert run_seeds(1, 5) != run_seeds(2, 5)
    assert run_seeds(1, 5) == run_seeds(1, 50)[:5]


def test_robustness_figures_of_known_rows():
    rows = [
        {
            "status": "ok",
            "clean": True,
            "min_clearance": 9.9 + 0.001 * k,
            "max_tracking_error": 0.01 * k,
            "rollovers": 0,
            "collisions": 0,
        }
        for k in range(99)
    ]
    rows.append(
        {
            "status": "ok",
            "clean": False,
            "min_clearance": 7.0,
            "max_tracking_error": 2.5,
            "rollovers": 2,
            "collisions": 1,
        }
    )
    rows.append(
        {
            "status": "error",
            "clean": None,
            "min_clearance": None,
            "max_tracking_error": None,
            "rollovers": None,
            "collisions": None,
        }
    )
    fig = robustness(rows)
    assert fig["runs"] == 101 and fig["clean"] == pytest.approx(99 / 101)
    assert fig["min_clearance"]["worst"] == 7.0
    # numpy's linear 1st percentile of the 100 least clearances: between the two smallest.
    assert fig["min_clearance"]["p01"] == pytest.approx(7.0 + 0.99 * (9.9 - 7.0))
    assert fig["max_tracking_error"] == 2.5
    assert (fig["rollovers"], fig["collisions"], fig["errors"]) == (1, 1, 1)


def test_monte_carlo_cases_carry_the_disturbance_and_their_seeds():
    d = parse_disturbance("slip=0.05,pose=0.05/0.5deg")
    cases = monte_carlo_cases("scene.toml", ["O", "A"], d, 3, 1, scene_text="x", pursuit={"slip_margin": 0.05})
    assert [c.disturb_params.seed for c in cases] == run_seeds(1, 3)
    assert all(c.disturb_params.with_seed(0) == d for c in cases)
    assert all(c.pursuit_params.slip_margin == 0.05 for c in cases)


def test_simulate_runs_a_seeded_monte_carlo_through_the_sweep():
    argv = [
        "simulate",
        "--route",
        "O",
        "30,20",
        "--disturb",
        "slip=0.05,push=50@0.2,pose=0.05/0.5deg",
        "--runs",
        "3",
        "--seed",
        "1",
        "--workers",
        "1",
        "--json",
    ]
    rc, out, err = run_arcpath(argv)
    fig = json.loads(out)
    assert set(fig) >= {"runs", "clean", "min_clearance", "max_tracking_error", "rollovers", "collisions"}
    assert set(fig["min_clearance"]) == {"worst", "p01"}
    assert fig["runs"] == 3 and fig["disturbance"] == "slip=0.05,push=50@0.2,pose=0.05/0.5deg"
    assert 0.0 <= fig["clean"] <= 1.0
    # It is reproducible: the same seed gives the same figures.
    rc2, out2, _ = run_arcpath(argv)
    assert (rc2, json.loads(out2)) == (rc, fig)
    assert rc == (0 if fig["clean"] == 1.0 else 4)
    if rc:
        assert err.endswith("runs not clean\n") and err.count("\n") == 1
    # Each run is one of the cases: simulating them alone, seed by seed, gives the same worst clearance.
    singles = []
    for seed in run_seeds(1, 3):
        _, one, _ = run_arcpath(
            [
                "simulate",
                "--route",
                "O",
                "30,20",
                "--disturb",
                fig["disturbance"],
                "--seed",
                str(seed),
                "--no-rrd",
                "--json",
            ]
        )
        singles.append(json.loads(one)["sim"]["min_clearance"])
    assert min(singles) == pytest.approx(fig["min_clearance"]["worst"], rel=1e-12)


def test_a_case_file_may_disturb_its_cases():
    from arcpath.sweep import CaseFileError, parse_cases

    from .common import SEED_SCENE

    data = {
        "case": [
            {"scene": str(SEED_SCENE), "route": ["O", "A"], "disturb": {"slip": 0.05, "pose_sigma": 0.05, "seed": 9}}
        ]
    }
    (case,) = parse_cases(data)
    assert case.disturb_params == Disturbance(slip=0.05, pose_sigma=0.05, seed=9)
    assert case.params == {"disturb.pose_sigma": 0.05, "disturb.seed": 9, "disturb.slip": 0.05}
    data["case"][0]["disturb"] = {"slip": 0.99}
    with pytest.raises(CaseFileError, match=r"case\[1\]\.disturb.*slip must be finite and >= 0.0 and <= 0.95"):
        parse_cases(data)
