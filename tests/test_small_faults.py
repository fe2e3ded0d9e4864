"""The small faults of issue 13: a zero-length route, the random scene's count,
missing output folders, a stopped run's "sim vs plan"."""

from __future__ import annotations

import json

from arcpath.planner.errors import EXIT_INPUT, EXIT_OK
from arcpath.planner.scene_io import load_scene
from arcpath.session import run_task
from arcpath.sim.params import SimParams

from .common import run_arcpath, seed_scene, strict_json


def test_a_route_that_starts_at_its_goal_is_a_clean_run_of_zero_seconds(tmp_path):
    rc, out, err = run_arcpath(["simulate", "--route", "O", "O", "--json", "--rrd", str(tmp_path / "oo.rrd")])
    assert rc == EXIT_OK and err == ""
    data = strict_json(out)
    assert data["planned"] == {"length": 0.0, "time": 0.0, "drive_time": 0.0}
    sim = data["sim"]
    assert sim["reached_goal"] is True and sim["clean"] is True and sim["time"] == 0.0 and sim["steps"] == 0
    assert [e["kind"] for e in data["events"]] == ["goal"]
    assert (tmp_path / "oo.rrd").is_file()
    rc, out, err = run_arcpath(["simulate", "--route", "O", "O", "--no-rrd"])
    assert rc == EXIT_OK and "(— vs drive time), goal reached" in out


def test_scene_random_writes_exactly_the_number_asked(tmp_path):
    """It wrote 199 of 200 (a polygon drawn self-touching was left out) and 49,470 of
    50,000 (which plan then refused: limit 10000). Now every count is exact and a
    count the loader would refuse is refused by the generator, in one line."""
    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.scene_io import MAX_OBSTACLES

    for asked in (200, 12):
        out = tmp_path / f"r{asked}.toml"
        rc, _, err = run_arcpath(["scene", "random", "--obstacles", str(asked), "--out", str(out)])
        assert rc == EXIT_OK and err == f"wrote {out}: {asked} obstacles, seed 0\n"
        assert len(load_scene(out).obstacles) == asked
    # across counts, seeds and densities (0.6 % to 4 % of the polygons come out self-touching or tiny)
    for asked in (0, 1, 7, 18, 40, 60, 333):
        for seed in range(6):
            for size in (None, 40.0 * asked**0.5 + 100.0):
                scene = random_scene(RandomSceneParams(asked, seed, size, clearance=3.0))
                assert len(scene.obstacles) == asked, (asked, seed, size)
                assert len({o.name for o in scene.obstacles}) == asked
    rc, out, err = run_arcpath(["scene", "random", "--obstacles", str(MAX_OBSTACLES + 1), "--out", str(tmp_path / "x")])
    assert rc == EXIT_INPUT and out == "" and err.count("\n") == 1
    assert f"0..{MAX_OBSTACLES}" in err and not (tmp_path / "x").exists()


def test_rrd_and_plot_treat_a_missing_folder_alike(tmp_path):
    rrd, png = tmp_path / "new" / "a" / "run.rrd", tmp_path / "other" / "b" / "run.png"
    rc, _, err = run_arcpath(["simulate", "--route", "O", "O", "--rrd", str(rrd), "--plot", str(png)])
    assert rc == EXIT_OK, err
    assert rrd.is_file() and png.is_file()  # both folders made
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    for flag, name in (("--rrd", "x.rrd"), ("--plot", "x.png")):
        rc, out, err = run_arcpath(
            [
                "simulate",
                "--route",
                "O",
                "O",
                "--no-rrd" if flag == "--plot" else "--json",
                flag,
                str(blocker / "sub" / name),
            ]
        )
        assert rc == EXIT_INPUT and out == "", (flag, err)
        assert err.count("\n") == 1 and f"{blocker} is not a directory" in err, (flag, err)
    rc, _, err = run_arcpath(["plan", "--route", "O", "A", "--plot", str(tmp_path / "p" / "q" / "plan.png")])
    assert rc == EXIT_OK and (tmp_path / "p" / "q" / "plan.png").is_file()


def test_a_stopped_run_has_no_sim_vs_plan_figure():
    scene = seed_scene()
    # wheels that give a fifth of every command: it stalls, behind its plan
    task = run_task(scene, ["O", "30,20"], [scene.point("O"), (30.0, 20.0)], sim_params=SimParams(speed_scale=0.2))
    assert not task.sim.reached_goal
    assert task.time_difference != task.time_difference  # nan: nothing to compare
    simulated = next(line for line in task.summary_lines() if line.lstrip().startswith("simulated"))
    assert "(— vs drive time), stopped: stalled" in simulated
    assert "%" not in simulated
    assert json.dumps(task.to_json(), allow_nan=False)
