"""``arcpath demo`` and :func:`arcpath.demo.run_demo`: the five seed tasks, their
files, the results table (markdown and strict JSON), not-clean runs, an
unwritable logs directory, Ctrl-C."""

from __future__ import annotations

import functools
import math
import re

import pytest

from arcpath.demo import (
    RESULTS_JSON,
    RESULTS_MD,
    STATUS_COMPLETED,
    STATUS_INTERRUPTED,
    SUMMARY_WIDTH,
    DemoTask,
    TaskFileError,
    check_logs_dir,
    load_tasks,
    run_demo,
)
from arcpath.planner.errors import EXIT_INPUT, EXIT_RUN_NOT_CLEAN
from arcpath.planner.tolerances import LENGTH_MATCH_TOL
from arcpath.session import RecordingPathError
from arcpath.sim.params import SimParams
from arcpath.sim.recording import read_recording

from .common import run_arcpath, seed_scene, strict_json

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: The seed paper's lengths (u) and ours for O→B, as the table prints them.
PAPER_OA, PAPER_OB, OURS_OB = "471.0372", "854.3759", "853.70"
#: The shortest seed task, for the tests that need any task at all.
QUICK = (DemoTask("O→A (fastest)", ("O", "A"), "time"),)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The whole demo, run once: (report, logs directory, progress calls)."""
    logs = tmp_path_factory.mktemp("demo") / "logs"
    calls: list[tuple[str, float]] = []
    report = run_demo(seed_scene(), logs, progress=lambda label, f: calls.append((label, f)))
    return report, logs, calls


@pytest.fixture(scope="module")
def results(demo):
    _, logs, _ = demo
    return strict_json((logs / RESULTS_JSON).read_text(encoding="utf-8"))


# -- the full demo -------------------------------------------------------------------------------------


def test_five_rows_all_clean(demo):
    report, _, _ = demo
    assert report.status == STATUS_COMPLETED and report.clean
    assert [r.task for r in report.rows] == [t.name for t in load_tasks().tasks]
    assert [(r.route, r.objective) for r in report.rows] == [(t.route, t.objective) for t in load_tasks().tasks]
    for row in report.rows:
        assert row.clean and row.reached_goal and row.failure is None, row
        assert row.collisions == row.rollovers == row.overspeeds == row.clearance_violations == 0


def test_each_task_has_a_recording_and_a_figure(demo):
    report, logs, _ = demo
    names = sorted(p.name for p in logs.iterdir())
    expected = sorted([r.rrd for r in report.rows] + [r.png for r in report.rows] + [RESULTS_MD, RESULTS_JSON])
    assert names == expected  # five .rrd, five .png, no partial or temporary files
    assert len({r.rrd for r in report.rows}) == 5 and len({r.png for r in report.rows}) == 5
    for row in report.rows:
        assert (logs / row.png).read_bytes()[:8] == PNG_SIGNATURE
    rec = read_recording(logs / report.rows[0].rrd)
    assert rec.has("world/plan") and rec.has("world/robot")


def test_sim_time_within_two_percent_of_the_plan(demo):
    report, _, _ = demo
    for row in report.rows:
        assert row.planned_time > 0
        assert abs(row.sim_time - row.planned_time) <= 0.02 * row.planned_time, row
        assert row.time_difference == pytest.approx((row.sim_time - row.drive_time) / row.drive_time)


def test_the_seed_runs_take_their_drive_time_within_0_2_percent(demo):
    report, _, _ = demo
    for row in report.rows:
        # From rest to rest, braking before each arc: longer than the paper's model ...
        assert row.drive_time > row.planned_time, row
        # ... and what the physics run takes.
        assert abs(row.sim_time / row.drive_time - 1.0) <= 0.002, row


def test_the_terminal_summary_fits_100_columns(demo):
    report, _, _ = demo
    lines = report.summary_table().splitlines()
    assert len(lines) == 1 + 5
    assert max(len(line) for line in lines) <= SUMMARY_WIDTH
    assert lines[0].split()[:2] == ["task", "objective"] and "drive" in lines[0]
    assert max(len(line) for line in report.markdown_table().splitlines()) > SUMMARY_WIDTH  # the full table


def test_lengths_match_the_paper_and_the_planner(demo):
    report, _, _ = demo
    by_task = {r.task: r for r in report.rows}
    assert by_task["O→A"].paper_length == 471.0372 and by_task["O→B"].paper_length == 854.3759
    assert abs(by_task["O→A"].planned_length - 471.0372) < LENGTH_MATCH_TOL
    assert by_task["O→B"].planned_length < by_task["O→B"].paper_length  # shorter than the paper's path
    for name in ("O→C", "O→A→B→C→O", "O→A (fastest)"):
        assert by_task[name].paper_length is None
    fastest, shortest = by_task["O→A (fastest)"], by_task["O→A"]
    assert fastest.planned_time < shortest.planned_time and fastest.planned_length >= shortest.planned_length


def test_results_json_is_strict_and_matches_the_rows(demo, results):
    report, logs, _ = demo
    assert results["status"] == "completed" and results["interrupted"] is None
    assert results["clean"] is True and results["not_clean"] == []
    assert results["finished_tasks"] == 5 and results["tasks"] == [t.name for t in load_tasks().tasks]
    assert results["scene"] == "cumcm2012-d" and results["started"] <= results["finished"]
    assert results["machine"]["python"] and results["machine"]["cpus"] >= 1
    assert results == report.to_json()
    assert len(results["rows"]) == 5
    for row, got in zip(report.rows, results["rows"]):
        assert got["task"] == row.task and got["route"] == list(row.route)
        for key in ("planned_length", "planned_time", "sim_time", "min_clearance", "max_tracking_error"):
            assert got[key] == getattr(row, key) and math.isfinite(got[key])
        assert (got["collisions"], got["rollovers"], got["rrd"], got["png"]) == (0, 0, row.rrd, row.png)
        assert (logs / got["rrd"]).is_file() and (logs / got["png"]).is_file()
    assert results["rows"][1]["paper_length"] == 854.3759 and results["rows"][2]["paper_length"] is None


def test_results_md_has_the_table_with_the_paper_figures(demo):
    report, logs, _ = demo
    text = (logs / RESULTS_MD).read_text(encoding="utf-8")
    assert PAPER_OA in text and PAPER_OB in text and OURS_OB in text
    assert report.markdown_table() in text
    table = report.markdown_table().splitlines()
    assert len(table) == 2 + 5 and all(line.startswith("|") and line.endswith("|") for line in table)
    header = [c.strip() for c in table[0].strip("|").split("|")]
    ob = dict(zip(header, (c.strip() for c in table[3].strip("|").split("|"))))
    assert ob["task"] == "O→B" and ob["paper length (u)"] == PAPER_OB and ob["planned length (u)"].startswith(OURS_OB)
    oc = dict(zip(header, (c.strip() for c in table[4].strip("|").split("|"))))
    assert oc["paper length (u)"] == ""  # blank where the paper has no figure
    assert ob["recording"] == f"`{report.rows[1].rrd}`" and ob["figure"] == f"`{report.rows[1].png}`"


def test_progress_names_each_task(demo):
    _, _, calls = demo
    labels = list(dict.fromkeys(label for label, _ in calls))
    assert labels == ["[1/5] O→A", "[2/5] O→B", "[3/5] O→C", "[4/5] O→A→B→C→O", "[5/5] O→A (fastest)"]
    for label in labels:
        fractions = [f for lab, f in calls if lab == label]
        assert fractions[0] == 0.0 and fractions[-1] == 1.0 and len(fractions) > 2
        assert all(0.0 <= f <= 1.0 for f in fractions)


# -- failures --------------------------------------------------------------------------------------------


def test_unwritable_logs_dir_fails_before_any_work(tmp_path, monkeypatch):
    import arcpath.demo

    def boom(*args, **kwargs):
        raise AssertionError("worked although the logs directory cannot be written")

    monkeypatch.setattr(arcpath.demo, "run_task", boom)
    monkeypatch.setattr(arcpath.demo.Planner, "plan", boom)
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    with pytest.raises(RecordingPathError, match="not a directory") as err:
        run_demo(seed_scene(), blocker)
    assert err.value.exit_code == EXIT_INPUT
    with pytest.raises(RecordingPathError, match="not a directory"):
        run_demo(seed_scene(), blocker / "logs")
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / RESULTS_JSON).mkdir()
    with pytest.raises(RecordingPathError, match="cannot write the results"):
        run_demo(seed_scene(), tmp_path / "logs")
    rc, out, err_text = run_arcpath(["demo", "--logs", str(blocker)])
    assert rc == EXIT_INPUT and out == ""
    assert err_text.count("\n") == 1 and str(blocker) in err_text and "not a directory" in err_text
    assert blocker.read_text() == "not a directory"


def test_check_logs_dir_creates_a_missing_directory(tmp_path):
    target = tmp_path / "new" / "logs"
    assert check_logs_dir(target) == target and target.is_dir()
    assert list(target.iterdir()) == []  # the write check leaves nothing behind


def test_a_run_that_is_not_clean_is_a_row_and_exit_4(tmp_path, monkeypatch):
    import arcpath.demo

    fast = SimParams(speed_scale=1.5)  # the controller overdrives the turns: a rollover stops the run
    reports = []

    def quick_demo(*args, **kwargs):
        reports.append(run_demo(*args, **kwargs, tasks=QUICK, sim_params=fast))
        return reports[-1]

    monkeypatch.setattr(arcpath.demo, "run_demo", quick_demo)
    rc, out, err = run_arcpath(["demo", "--logs", str(tmp_path)])
    assert rc == EXIT_RUN_NOT_CLEAN
    assert out.startswith("task ") and "O→A (fastest)" in out and " NO" in out
    assert max(len(line) for line in out.splitlines()) <= SUMMARY_WIDTH
    assert "arcpath demo: O→A (fastest): run not clean" in err and "rollover" in err
    (report,) = reports
    assert report.status == STATUS_COMPLETED and not report.clean
    (row,) = report.not_clean
    assert row.task == "O→A (fastest)" and not row.clean and row.rollovers >= 1 and "rollover" in row.failure
    results = strict_json((tmp_path / RESULTS_JSON).read_text(encoding="utf-8"))
    assert results["status"] == "completed" and results["clean"] is False
    assert results["not_clean"] == ["O→A (fastest)"] and results["rows"][0]["clean"] is False
    md = (tmp_path / RESULTS_MD).read_text(encoding="utf-8")
    assert "**no**" in md and row.failure in md


def test_unknown_route_point_fails_before_any_work(tmp_path):
    with pytest.raises(Exception, match="unknown point 'Z'") as err:
        run_demo(seed_scene(), tmp_path, tasks=(DemoTask("O→Z", ("O", "Z")),))
    assert err.value.exit_code == EXIT_INPUT
    assert list(tmp_path.iterdir()) == []


def test_demo_task_rejects_bad_values():
    with pytest.raises(ValueError, match="objective"):
        DemoTask("x", ("O", "A"), "fastest")
    with pytest.raises(ValueError, match="two points"):
        DemoTask("x", ("O",))
    with pytest.raises(ValueError, match="paper_length"):
        DemoTask("x", ("O", "A"), paper_length=-1.0)


# -- Ctrl-C ----------------------------------------------------------------------------------------------


class _InterruptDuringTask:
    """A progress callback raising KeyboardInterrupt once the simulation of task ``label`` reports."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.calls = 0

    def __call__(self, label: str, fraction: float) -> None:
        if label == self.label:
            self.calls += 1
            if self.calls >= 2:  # the first call is the task's start, before planning
                raise KeyboardInterrupt


def test_interrupt_keeps_what_was_done(tmp_path):
    with pytest.raises(KeyboardInterrupt) as err:
        run_demo(seed_scene(), tmp_path, progress=_InterruptDuringTask("[2/5] O→B"))
    report = err.value.demo_report
    assert report.status == STATUS_INTERRUPTED and report.stopped_task == "O→B"
    (first,) = report.rows
    assert first.task == "O→A" and first.clean
    partial = report.partial_recording
    assert partial is not None and partial.endswith(".partial.rrd")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [first.rrd, first.png, partial, RESULTS_MD, RESULTS_JSON]
    )
    results = strict_json((tmp_path / RESULTS_JSON).read_text(encoding="utf-8"))
    assert results["status"] == "interrupted" and results["finished_tasks"] == 1
    assert results["interrupted"]["task"] == "O→B" and results["interrupted"]["partial_recording"] == partial
    assert [r["task"] for r in results["rows"]] == ["O→A"] and results["rows"][0]["clean"] is True
    assert "interrupted during O→B" in (tmp_path / RESULTS_MD).read_text(encoding="utf-8")
    done = read_recording(tmp_path / first.rrd)  # finished file intact
    assert done.has("world/plan") and done.rows["/world/robot"] > 0
    assert not any("aborted" in row.text for row in done.texts("events"))
    cut = read_recording(tmp_path / partial)  # partial file closed and readable
    assert cut.has("world/plan")
    assert any(row.level == "ERROR" and "interrupted" in row.text for row in cut.texts("events"))


def test_cli_interrupt_exits_130_and_says_what_was_done(tmp_path, monkeypatch):
    import arcpath.demo
    import arcpath.progress

    def interrupt(self, fraction, note=""):
        if fraction > 0.0:
            raise KeyboardInterrupt

    monkeypatch.setattr(arcpath.progress.ProgressBar, "__call__", interrupt)
    monkeypatch.setattr(arcpath.demo, "run_demo", functools.partial(arcpath.demo.run_demo, tasks=QUICK))
    rc, out, err = run_arcpath(["demo", "--logs", str(tmp_path), "--progress"])
    assert rc == 130 and out == ""
    assert "interrupted during O→A (fastest): 0 of 1 tasks finished" in err and str(tmp_path / RESULTS_JSON) in err
    results = strict_json((tmp_path / RESULTS_JSON).read_text(encoding="utf-8"))
    assert results["status"] == "interrupted" and results["rows"] == []
    assert (tmp_path / results["interrupted"]["partial_recording"]).is_file()


# -- the task list, data beside the scene ------------------------------------------------------------


def test_seed_task_list_is_the_papers_five_tasks_with_its_figures():
    seed = load_tasks()
    assert seed.scene_name == seed_scene().name == "cumcm2012-d"
    assert [(t.name, t.route, t.objective, t.paper_length) for t in seed.tasks] == [
        ("O→A", ("O", "A"), "length", 471.0372),
        ("O→B", ("O", "B"), "length", 854.3759),
        ("O→C", ("O", "C"), "length", None),
        ("O→A→B→C→O", ("O", "A", "B", "C", "O"), "length", None),
        ("O→A (fastest)", ("O", "A"), "time", None),
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('scene = "s"\n', r"task: expected one or more \[\[task\]\] tables"),
        ('scene = "s"\ncolour = 1\n[[task]]\nname = "a"\nroute = ["O", "A"]\n', "colour: unknown field"),
        ('[[task]]\nname = "a"\nroute = "OA"\n', r"task\[1\]\.route: expected a list of point names"),
        ('[[task]]\nname = "a"\nroute = ["O", "A"]\nspeed = 3\n', r"task\[1\]\.speed: unknown field"),
        (
            '[[task]]\nname = "a"\nroute = ["O", "A"]\npaper_length = "long"\n',
            r"task\[1\]\.paper_length: expected a number",
        ),
        ('[[task]]\nname = "a"\nroute = ["O"]\n', r"task\[1\]: DemoTask a: a route needs at least two points"),
        ('[[task]]\nname = "a"\nroute = ["O", "A"]\nobjective = "fun"\n', r"task\[1\]: .*objective must be one of"),
        ("[[task]\n", "invalid TOML"),
    ],
)
def test_bad_task_files_are_one_line_errors_naming_the_field(tmp_path, text, message):
    path = tmp_path / "bad.tasks.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(TaskFileError, match=rf"^{re.escape(str(path))}: {message}") as info:
        load_tasks(path)
    assert info.value.exit_code == 2 and "\n" not in str(info.value)
