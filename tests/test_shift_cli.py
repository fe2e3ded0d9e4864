"""``arcpath fleet`` on a shift file: tasks planned online, driven, reported; ``--until`` and
``--breakdown``; flags of the other kind of fleet file refused with one line (exit 2)."""

from __future__ import annotations

import json

import pytest

from arcpath.cli import main

from .common import REPO

HEAD = f'scene = "{REPO / "scenes" / "warehouse-3x5.toml"}"\ndwell = 4.0\n'
ROBOTS = '[[robots]]\nname = "a"\nstart = "dock1"\n[[robots]]\nname = "b"\nstart = "dock9"\n'
TASKS = (
    '[[tasks]]\nname = "t1"\npickup = "rack1-north"\ndrop = "station1"\nrelease = 0.0\n'
    '[[tasks]]\nname = "t2"\npickup = "rack3-south"\ndrop = "station3"\nrelease = 5.0\n'
    '[[tasks]]\nname = "t3"\npickup = "rack2-north"\ndrop = "station2"\nrelease = 20.0\n'
)


@pytest.fixture(scope="module")
def shift_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("shift") / "s.toml"
    path.write_text(HEAD + ROBOTS + TASKS)
    return str(path)


def _json(capsys, args: list[str]) -> tuple[int, dict]:
    code = main(["fleet", *args, "--json", "--no-rrd"])
    return code, json.loads(capsys.readouterr().out)


def test_a_shift_is_planned_driven_and_reported(shift_file, capsys) -> None:
    code, out = _json(capsys, [shift_file])
    assert code == 0
    assert out["completed"] == 3 and out["left_undone"] == []
    assert out["robot_contacts"] == 0 and out["collisions"] == 0
    assert out["min_separation"] >= out["separation"]
    releases = {"t1": 0.0, "t2": 5.0, "t3": 20.0}
    for task in out["tasks"]:
        assert task["robot"] in ("a", "b")
        # released, then picked after a drive and the dwell, then dropped a drive and a dwell later
        assert task["release"] == releases[task["name"]]
        assert task["picked"] >= task["release"] + 4.0
        assert task["dropped"] >= task["picked"] + 4.0
    drops = [t["dropped"] for t in out["tasks"]]
    assert out["makespan"] >= max(drops)
    assert out["throughput_per_hour"] == pytest.approx(3 / (out["makespan"] / 3600.0))
    flows = sorted(t["dropped"] - t["release"] for t in out["tasks"])
    assert out["flow_time"]["mean"] == pytest.approx(sum(flows) / 3)
    assert out["makespan"] >= out["lower_bound"] > 0
    assert out["replan_ms"]["p50"] is not None


def test_until_ends_the_shift_with_exit_4_naming_what_was_left(shift_file, capsys) -> None:
    code = main(["fleet", shift_file, "--no-rrd", "--until", "15"])
    captured = capsys.readouterr()
    assert code == 4
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "tasks left undone at t=15.00 s" in err[0] and "t3 (never assigned)" in err[0]


def test_a_breakdown_is_gone_round_and_every_task_is_still_done(shift_file, capsys) -> None:
    code, out = _json(capsys, [shift_file, "--breakdown", "a:10:30"])
    assert code == 0
    assert out["breakdowns"] == [{"robot": "a", "at": 10.0, "duration": 30.0}]
    assert out["completed"] == 3 and out["robot_contacts"] == 0 and out["collisions"] == 0


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--breakdown", "zz:1:1"], "--breakdown: unknown robot 'zz'"),
        (["--delay", "a:1:1"], "--delay is for a fleet of routes"),
    ],
)
def test_bad_shift_flags_are_one_line_errors(shift_file, capsys, extra, needle) -> None:
    assert main(["fleet", shift_file, "--no-rrd", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_a_bad_until_is_refused_by_the_parser(shift_file, capsys) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["fleet", shift_file, "--no-rrd", "--until", "-3"])
    assert stop.value.code == 2 and "needs S > 0" in capsys.readouterr().err


def test_shift_flags_on_a_route_fleet_are_refused(tmp_path, capsys) -> None:
    f = tmp_path / "f.toml"
    f.write_text(
        f'scene = "{REPO / "scenes" / "warehouse-3x5.toml"}"\n[[robots]]\nname = "a"\nroute = ["dock1", "station1"]\n'
    )
    assert main(["fleet", str(f), "--no-rrd", "--breakdown", "a:1:1"]) == 2
    assert "--breakdown is for a shift" in capsys.readouterr().err
