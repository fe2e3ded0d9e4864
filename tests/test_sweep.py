"""``arcpath sweep`` and :mod:`arcpath.sweep`: case files, rows, the local pool, a Dask
cluster (loopback only), and the command's outputs and exit codes."""

from __future__ import annotations

import json
import pathlib
import sys

import pytest

from arcpath.planner.errors import EXIT_BUG, EXIT_INPUT, EXIT_OK, EXIT_RUN_NOT_CLEAN
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.scene_io import scene_to_toml
from arcpath.sim.types import END_GOAL, END_TIME_LIMIT
from arcpath.sweep import (
    ROW_FIELDS,
    Case,
    CaseFileError,
    MissingExtraError,
    load_cases,
    results_table,
    run_case,
    run_sweep,
    summarize,
)

from .common import run_arcpath

#: Tiny floors: 2 obstacles on 60 x 60, routes of 5..40 u (a few simulated seconds each).
TINY = {"obstacles": 2, "size": 60.0}

CASES_TOML = """
[[case]]
scene = "floor.toml"
route = ["O", "Z"]
objective = "time"
[case.pursuit]
lookahead_gain = 0.5

[[case]]
id = "bad point"
random_scene = { obstacles = 2, seed = 7, size = 60.0 }
route = ["O", "Q"]

[random]
floors = 2
obstacles = 2
size = 60.0
seed = 1
routes = [["O", "A"], ["A", "B"]]
objectives = ["length"]
[random.robot]
wheel_max_accel = 25.0
"""

CASES_JSON = {
    "case": [
        {"scene": "floor.toml", "route": ["O", "Z"], "objective": "time", "pursuit": {"lookahead_gain": 0.5}},
        {"id": "bad point", "random_scene": {"obstacles": 2, "seed": 7, "size": 60.0}, "route": ["O", "Q"]},
    ],
    "random": {
        "floors": 2,
        "obstacles": 2,
        "size": 60.0,
        "seed": 1,
        "routes": [["O", "A"], ["A", "B"]],
        "objectives": ["length"],
        "robot": {"wheel_max_accel": 25.0},
    },
}


def _timeless(rows: list[dict]) -> list[dict]:
    """The rows without their wall times (the only field that differs between runs)."""
    return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]


@pytest.fixture(scope="module")
def case_dir(tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("sweep")
    (d / "floor.toml").write_text(scene_to_toml(random_scene(RandomSceneParams(seed=4, **TINY))))
    (d / "cases.toml").write_text(CASES_TOML)
    (d / "cases.json").write_text(json.dumps(CASES_JSON))
    return d


@pytest.fixture(scope="module")
def cases(case_dir) -> list[Case]:
    return load_cases(case_dir / "cases.toml")


@pytest.fixture(scope="module")
def serial_rows(cases) -> list[dict]:
    return run_sweep(cases, workers=1)


# --- case files ----------------------------------------------------------------


def test_load_cases_expands_singles_then_generators(cases, case_dir):
    assert [c.id for c in cases] == ["1", "bad point", "3", "4", "5", "6"]
    first = cases[0]
    assert first.scene == str(case_dir / "floor.toml")  # relative to the case file
    assert first.scene_text == (case_dir / "floor.toml").read_text()
    assert first.route == ("O", "Z") and first.objective == "time"
    assert first.pursuit == {"lookahead_gain": 0.5} and first.pursuit_params.lookahead_gain == 0.5
    assert cases[1].scene == RandomSceneParams(seed=7, **TINY)
    generated = cases[2:]
    assert [(c.scene.seed, c.route) for c in generated] == [
        (1, ("O", "A")),
        (1, ("A", "B")),
        (2, ("O", "A")),
        (2, ("A", "B")),
    ]
    assert all(c.robot_params.wheel_max_accel == 25.0 and c.objective == "length" for c in generated)
    assert generated[0].params == {"robot.wheel_max_accel": 25.0}


def test_json_case_file_gives_the_same_cases(cases, case_dir):
    assert load_cases(case_dir / "cases.json") == cases


def test_cases_pickle_and_hash_by_value(cases):
    import pickle

    again = pickle.loads(pickle.dumps(cases))
    assert again == cases
    assert [hash(c) for c in again] == [hash(c) for c in cases]
    assert again[0].pursuit_params == cases[0].pursuit_params


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"pursuit": {"lookahead_gain": -1.0}}, "PursuitParams.lookahead_gain must be finite and >= 0"),
        ({"pursuit": {"look_ahead": 1.0}}, "pursuit.look_ahead: unknown PursuitParams field"),
        ({"robot": {"radius": "big"}}, 'robot.radius: expected a number, got "big"'),
        ({"sim": {"stop_on_rollover": 1}}, "sim.stop_on_rollover: expected true or false"),
        ({"sim": {"batch_steps": 2.5}}, "sim.batch_steps: expected an integer"),
        ({"sim": {"dt": 0.01, "control_rate": 30.0}}, "whole number of physics steps"),
    ],
)
def test_case_checks_overrides_by_building_the_dataclasses(overrides, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(".", r"\.")):
        Case(scene="x.toml", route=("O", "A"), **overrides)


def test_case_checks_route_and_objective():
    with pytest.raises(ValueError, match="route: needs at least two points"):
        Case(scene="x.toml", route=("O",))
    with pytest.raises(ValueError, match=r"route\[2\]: expected a point name"):
        Case(scene="x.toml", route=("O", 3))
    with pytest.raises(ValueError, match="objective: expected one of length, time"):
        Case(scene="x.toml", route=("O", "A"), objective="energy")
    assert Case(scene="x.toml", route=["O", "A"]).route == ("O", "A")


@pytest.mark.parametrize(
    ("name", "text", "where"),
    [
        ("a.toml", '[[case]]\nroute = ["O"', "a.toml: invalid TOML"),
        ("a.json", '{"case": [', "a.json: invalid JSON"),
        ("a.json", '{"random": {"floors": NaN}}', "a.json: invalid JSON: NaN is not a number"),
        ("a.yaml", "case: []", "a.yaml: expected a case file ending in .toml or .json"),
        ("a.toml", "", "a.toml: no cases"),
        ("a.toml", "cases = []", "a.toml: cases: unknown key (known: case, random)"),
        ("a.toml", '[[case]]\nroute = ["O", "A"]', "a.toml: case[1]: give exactly one of scene"),
        (
            "a.toml",
            '[[case]]\nscene = "missing.toml"\nroute = ["O", "A"]',
            "case[1].scene: {dir}/missing.toml: file not found",
        ),
        (
            "a.toml",
            '[[case]]\nscene = "floor.toml"\nroute = "O A"',
            "a.toml: case[1].route: expected a list of point names",
        ),
        (
            "a.toml",
            '[[case]]\nscene = "floor.toml"\nroute = ["O", "A"]\nspeed = 3',
            "a.toml: case[1].speed: unknown key",
        ),
        (
            "a.toml",
            '[[case]]\nscene = "floor.toml"\nroute = ["O", "A"]\n[case.pursuit]\nlookahead_gain = "x"',
            "a.toml: case[1].pursuit.lookahead_gain: expected a number",
        ),
        (
            "a.toml",
            '[[case]]\nscene = "floor.toml"\nroute = ["O", "A"]\nobjective = "fast"',
            "a.toml: case[1].objective: expected one of length, time",
        ),
        (
            "a.toml",
            (
                '[[case]]\nid = "x"\nscene = "floor.toml"\nroute = ["O", "A"]\n'
                '[[case]]\nid = "x"\nscene = "floor.toml"\nroute = ["O", "B"]'
            ),
            'a.toml: case[2].id: duplicate id "x" (also case 1)',
        ),
        (
            "a.toml",
            '[[case]]\nrandom_scene = { obstacles = -1 }\nroute = ["O", "A"]',
            "a.toml: case[1].random_scene: obstacles must be in 0..10000 (the most a scene file may hold)",
        ),
        (
            "a.toml",
            '[random]\nfloors = 0\nobstacles = 2\nroutes = [["O", "A"]]',
            "a.toml: random.floors: expected an integer >= 1, got 0",
        ),
        ("a.toml", '[random]\nfloors = 2\nroutes = [["O", "A"]]', "a.toml: random.obstacles: missing"),
        (
            "a.toml",
            '[random]\nfloors = 2\nobstacles = 2.5\nroutes = [["O", "A"]]',
            "a.toml: random.obstacles: expected an integer, got 2.5",
        ),
        (
            "a.toml",
            '[random]\nfloors = 2\nobstacles = 2\nroutes = [["O", "A"], ["O"]]',
            "a.toml: random.routes[2]: needs at least two points",
        ),
        (
            "a.toml",
            '[random]\nfloors = 2\nobstacles = 2\nroutes = [["O", "A"]]\nobjectives = ["length", 1]',
            "a.toml: random.objectives[2]: expected one of length, time",
        ),
        (
            "a.toml",
            '[random]\nfloors = 2\nobstacles = 2\nroutes = [["O", "A"]]\n[random.sim]\nspeed_scale = 0',
            "a.toml: random.sim: SimParams.speed_scale must be finite",
        ),
        (
            "a.toml",
            (
                '[[random]]\nfloors = 2\nobstacles = 2\nroutes = [["O", "A"]]\n'
                "[[random]]\nfloors = 1\nobstacles = 2\nroutes = []"
            ),
            "a.toml: random[2].routes: expected a non-empty list",
        ),
        (
            "a.toml",
            '[random]\nfloors = 1000000\nobstacles = 2\nroutes = [["O", "A"], ["A", "B"]]',
            "a.toml: random.floors: too many cases: 2000000",
        ),
    ],
)
def test_bad_case_files_give_one_line_naming_the_field(case_dir, tmp_path, name, text, where):
    (tmp_path / "floor.toml").write_text((case_dir / "floor.toml").read_text())
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(CaseFileError) as info:
        load_cases(path)
    message = str(info.value)
    assert "\n" not in message
    assert where.format(dir=tmp_path) in message
    assert info.value.exit_code == EXIT_INPUT


def test_the_example_case_file_loads():
    from .common import REPO, SEED_SCENE

    cases = load_cases(REPO / "docs" / "sweep-example.toml")
    assert len(cases) == 3 + 20 * 2
    assert pathlib.Path(cases[0].scene).resolve() == SEED_SCENE
    assert cases[1].pursuit_params.lookahead_gain == 0.8 and cases[2].objective == "time"
    assert [c.scene.seed for c in cases[3::2]] == list(range(1, 21))


def test_missing_case_file(tmp_path):
    with pytest.raises(CaseFileError, match="nope.toml: file not found"):
        load_cases(tmp_path / "nope.toml")


# --- running cases ---------------------------------------------------------------


def test_rows_in_case_order_with_every_field(serial_rows, cases):
    assert [r["case"] for r in serial_rows] == [c.id for c in cases]
    for row in serial_rows:
        assert tuple(row) == ROW_FIELDS
        json.dumps(row, allow_nan=False)  # strict JSON
        assert row["wall_time"] > 0


def test_ok_rows_carry_the_plan_and_the_run(serial_rows):
    ok = [r for i, r in enumerate(serial_rows) if i != 1]
    for row in ok:
        assert row["status"] == "ok" and row["clean"] is True and row["reached_goal"] is True
        assert row["end_reason"] == END_GOAL and row["error"] is None
        assert row["planned_length"] > 1.0
        # the robot starts and stops at rest: a little slower than the plan, never faster
        assert row["planned_time"] <= row["sim_time"] <= row["planned_time"] + 2.0
        assert row["collisions"] == row["rollovers"] == row["overspeeds"] == row["clearance_violations"] == 0
        assert row["min_clearance"] >= 10.0 - 0.01 and row["max_tracking_error"] < 0.5
    assert serial_rows[0]["scene"] == "random-2-4" and serial_rows[0]["objective"] == "time"
    assert serial_rows[0]["params"] == {"pursuit.lookahead_gain": 0.5}
    assert [r["scene"] for r in serial_rows[2:]] == ["random-2-1"] * 2 + ["random-2-2"] * 2


def test_arcpath_error_gives_an_error_row_and_the_sweep_goes_on(serial_rows):
    row = serial_rows[1]
    assert row["status"] == "error" and row["error_type"] == "RouteError"
    assert "unknown point 'Q'" in row["error"]
    assert row["case"] == "bad point" and row["scene"] == "random-2-7" and row["route"] == ["O", "Q"]
    assert row["clean"] is None and row["planned_length"] is None and row["traceback"] is None
    assert serial_rows[2]["status"] == "ok"


def test_blocked_coordinate_point_is_an_error_row(cases):
    scene = random_scene(cases[2].scene)
    ob = scene.obstacles[0]
    x, y = ob.center if hasattr(ob, "center") else ob.vertices[0]  # on the obstacle: closer than the clearance
    case = Case(scene=cases[2].scene, route=("O", f"{x},{y}"))
    row = run_case(case)
    assert row["status"] == "error" and row["error_type"] == "RouteError"


def test_not_clean_run_is_an_ok_row_that_is_not_clean(cases):
    case = Case(scene=cases[2].scene, route=cases[2].route, sim={"time_limit": 0.5})
    row = run_case(case)
    assert row["status"] == "ok" and row["clean"] is False and row["reached_goal"] is False
    assert row["end_reason"] == END_TIME_LIMIT and row["sim_time"] == pytest.approx(0.5, abs=0.02)


def test_unexpected_exception_is_a_crash_row(cases, monkeypatch):
    import arcpath.sweep

    real = arcpath.sweep.rows.run_task

    def flaky(scene, labels, *args, **kwargs):
        if list(labels) == ["A", "B"]:
            raise RuntimeError("boom\nsecond line")
        return real(scene, labels, *args, **kwargs)

    monkeypatch.setattr(arcpath.sweep.rows, "run_task", flaky)
    rows = run_sweep(cases[2:4], workers=1)
    assert rows[0]["status"] == "ok"
    assert rows[1]["status"] == "crash" and rows[1]["error"] == "boom second line"
    assert "RuntimeError: boom" in rows[1]["traceback"]
    assert summarize(rows)["crashes"] == 1


def test_run_case_is_a_pure_function_of_the_case(cases, serial_rows):
    assert _timeless([run_case(cases[0])]) == _timeless(serial_rows[:1])


def test_case_with_a_path_only_reads_the_file(case_dir, serial_rows):
    case = Case(
        scene=case_dir / "floor.toml", route=("O", "Z"), objective="time", pursuit={"lookahead_gain": 0.5}, id="1"
    )
    assert case.scene_text is None
    assert _timeless([run_case(case)]) == _timeless(serial_rows[:1])


def test_process_pool_gives_the_serial_rows(cases, serial_rows):
    calls = []
    rows = run_sweep(cases, workers=2, progress=lambda done, total: calls.append((done, total)))
    assert _timeless(rows) == _timeless(serial_rows)
    assert calls == [(k, len(cases)) for k in range(1, len(cases) + 1)]


def test_workers_must_be_positive(cases):
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        run_sweep(cases, workers=0)


def test_summary_and_table(serial_rows):
    s = summarize(serial_rows)
    assert (s["cases"], s["clean"], s["not_clean"], s["errors"], s["crashes"]) == (6, 5, 0, 1, 0)
    lines = results_table(serial_rows).splitlines()
    assert len(lines) == 2 + len(serial_rows)
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    assert "| bad point | random-2-7 | O -> Q |" in lines[3]
    assert "pursuit.lookahead_gain=0.5" in lines[2]


# --- the command -------------------------------------------------------------------


def test_cli_writes_table_and_json_and_exits_4_on_a_failed_case(case_dir, tmp_path, serial_rows):
    out, js = tmp_path / "results.md", tmp_path / "results.json"
    rc, stdout, stderr = run_arcpath(
        ["sweep", str(case_dir / "cases.toml"), "--workers", "1", "--out", str(out), "--json", str(js), "--no-progress"]
    )
    assert rc == EXIT_RUN_NOT_CLEAN
    assert "6 cases: 5 clean, 0 not clean, 1 error" in stdout and "wall time" in stdout
    assert "| case |" not in stdout  # the table went to the file
    assert out.read_text() == results_table(json.loads(js.read_text()))
    assert _timeless(json.loads(js.read_text())) == _timeless(serial_rows)
    assert stderr.strip().splitlines() == [next(line for line in stderr.splitlines() if "case bad point" in line)]
    assert "error: RouteError: unknown point 'Q'" in stderr


def test_cli_exit_0_when_every_case_is_clean(case_dir, tmp_path):
    path = tmp_path / "clean.toml"
    path.write_text('[random]\nfloors = 1\nobstacles = 2\nsize = 60.0\nseed = 2\nroutes = [["O", "A"]]\n')
    rc, stdout, stderr = run_arcpath(["sweep", str(path), "--workers", "1"])
    assert rc == EXIT_OK and stderr == ""
    assert stdout.startswith("| case |") and "1 case: 1 clean, 0 not clean, 0 errors" in stdout


def test_cli_exit_4_when_a_case_is_not_clean(tmp_path):
    path = tmp_path / "late.toml"
    path.write_text(
        '[random]\nfloors = 1\nobstacles = 2\nsize = 60.0\nseed = 2\nroutes = [["O", "A"]]\n'
        "[random.sim]\ntime_limit = 0.5\n"
    )
    rc, stdout, stderr = run_arcpath(["sweep", str(path), "--workers", "1"])
    assert rc == EXIT_RUN_NOT_CLEAN
    assert "0 clean, 1 not clean" in stdout and "not clean: time limit" in stderr


def test_cli_exit_1_when_a_case_crashes(tmp_path, monkeypatch):
    import arcpath.sweep

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(arcpath.sweep.rows, "run_task", broken)
    path = tmp_path / "c.toml"
    path.write_text('[random]\nfloors = 1\nobstacles = 2\nsize = 60.0\nroutes = [["O", "A"]]\n')
    rc, stdout, stderr = run_arcpath(["sweep", str(path), "--workers", "1"])
    assert rc == EXIT_BUG and "1 crashed" in stdout
    assert "crash: ZeroDivisionError" in stderr and "Traceback (most recent call last)" in stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--workers", "0"], "0: must be >= 1"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "not allowed with argument"),
        (["--out", "/dev/null/r.md"], "cannot create its directory: /dev/null is not a directory"),
    ],
)
def test_cli_bad_options_exit_2(case_dir, argv, message):
    rc, stdout, stderr = run_arcpath(["sweep", str(case_dir / "cases.toml"), *argv])
    assert rc == EXIT_INPUT and message in stderr and stdout == ""


def test_cli_bad_case_file_exits_2_with_one_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[random]\nfloors = "many"\n')
    rc, stdout, stderr = run_arcpath(["sweep", str(path)])
    assert rc == EXIT_INPUT and stdout == ""
    assert stderr == f'arcpath sweep: {path}: random.floors: expected an integer >= 1, got "many"\n'


def test_scheduler_without_dask_names_the_extra(case_dir, cases, monkeypatch):
    for name in ("dask", "dask.distributed", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # import fails as if not installed
    rc, stdout, stderr = run_arcpath(["sweep", str(case_dir / "cases.toml"), "--scheduler", "tcp://127.0.0.1:1"])
    assert rc == EXIT_INPUT and stdout == ""
    assert stderr.count("\n") == 1 and "pip install -e '.[dask]'" in stderr
    with pytest.raises(MissingExtraError, match=r"the dask extra"):
        run_sweep(cases, scheduler="tcp://127.0.0.1:1")


# --- a Dask cluster (last: its threads stay out of the forked pool above) ---------


def test_dask_cluster_gives_the_local_rows(cases, case_dir, serial_rows, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        calls = []
        rows = run_sweep(cases, scheduler=cluster.scheduler_address, progress=lambda done, total: calls.append(done))
        assert _timeless(rows) == _timeless(serial_rows)
        assert calls == list(range(1, len(cases) + 1))
        # a case naming only a file travels with the file's text
        path_case = Case(
            scene=str(case_dir / "floor.toml"),
            route=("O", "Z"),
            objective="time",
            pursuit={"lookahead_gain": 0.5},
            id="1",
        )
        assert _timeless(run_sweep([path_case], scheduler=cluster.scheduler_address)) == _timeless(serial_rows[:1])
        js = tmp_path / "r.json"
        rc, stdout, _ = run_arcpath(
            ["sweep", str(case_dir / "cases.toml"), "--scheduler", cluster.scheduler_address, "--json", str(js)]
        )
        assert rc == EXIT_RUN_NOT_CLEAN and f"on {cluster.scheduler_address}" in stdout
        assert _timeless(json.loads(js.read_text())) == _timeless(serial_rows)


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("nonsense://x", "not a Dask scheduler address: 'nonsense://x' (unknown address scheme"),
        ("tcp://", "not a Dask scheduler address: 'tcp://' (no host)"),
        ("tcp://127.0.0.1:1", "cannot connect to the Dask scheduler at tcp://127.0.0.1:1"),  # nothing listens
    ],
)
def test_unusable_scheduler_is_one_line_exit_2(cases, monkeypatch, address, message):
    pytest.importorskip("dask.distributed")
    import arcpath.sweep

    monkeypatch.setattr(arcpath.sweep.executors, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(arcpath.sweep.SchedulerError) as info:
        run_sweep(cases[:1], scheduler=address)
    assert message in str(info.value) and "\n" not in str(info.value)
    assert info.value.exit_code == EXIT_INPUT
