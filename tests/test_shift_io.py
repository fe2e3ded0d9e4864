"""Shift files (planner/fleet_io.py): robots with a start, listed tasks and a seeded task stream,
each mistake a one-line error (exit 2) naming the field; fleet files keep their meaning."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.errors import EXIT_INPUT
from arcpath.planner.fleet.tasks import ShiftRobot, Task
from arcpath.planner.fleet_io import (
    Fleet,
    FleetError,
    Shift,
    fleet_kind,
    load_any,
    load_fleet,
    load_shift,
    parse_fleet,
    parse_shift,
    stream_tasks,
)
from arcpath.planner.scene_io import load_scene

from .common import REPO

WAREHOUSE = REPO / "scenes" / "warehouse-3x5.toml"
HEAD = 'scene = "warehouse-3x5"\n'
ROBOTS = '[[robots]]\nname = "a"\nstart = "dock1"\n[[robots]]\nname = "b"\nstart = "dock3"\n'
TASKS = (
    '[[tasks]]\nname = "t2"\npickup = "rack3-south"\ndrop = "station2"\nrelease = 12.5\n'
    '[[tasks]]\nname = "t1"\npickup = "rack1-north"\ndrop = "station1"\nrelease = 12.5\n'
    '[[tasks]]\nname = "t0"\npickup = "rack15-north"\ndrop = "station5"\n'
)
STREAM = '[stream]\nrate = 180.0\nseed = 4\npickups = ["rack*-*"]\ndrops = ["station*"]\nuntil = 1200.0\n'
GOOD = HEAD + "dwell = 5.0\n" + ROBOTS + TASKS


def test_reads_a_shift() -> None:
    shift = parse_shift(GOOD, "s.toml")
    scene = load_scene(WAREHOUSE)
    assert shift.scene == scene and shift.dwell == 5.0 and shift.separation == 6.0 and shift.until == math.inf
    assert shift.robots == (
        ShiftRobot("a", "dock1", scene.point("dock1")),
        ShiftRobot("b", "dock3", scene.point("dock3")),
    )
    # sorted by release, then name
    assert [t.name for t in shift.tasks] == ["t0", "t1", "t2"]
    assert shift.tasks[2] == Task(
        "t2", "rack3-south", "station2", scene.point("rack3-south"), scene.point("station2"), 12.5
    )
    assert shift.source == "s.toml"
    assert fleet_kind({"robots": [{"start": "dock1"}]}) == "shift"
    assert fleet_kind({"robots": [{"route": ["a", "b"]}]}) == "fleet"


def test_stream_and_tasks_together() -> None:
    shift = parse_shift(HEAD + ROBOTS + TASKS + STREAM)
    assert shift.until == 1200.0 and shift.dwell == 0.0
    names = [t.name for t in shift.tasks]
    assert {"t0", "t1", "t2"} <= set(names) and len(names) == len(set(names))
    assert [(t.release, t.name) for t in shift.tasks] == sorted((t.release, t.name) for t in shift.tasks)
    faces = {n for n, _ in shift.scene.points if n.startswith("rack")}
    stations = {n for n, _ in shift.scene.points if n.startswith("station")}
    streamed = [t for t in shift.tasks if t.name.startswith("s")]
    assert streamed and all(t.pickup in faces and t.drop in stations for t in streamed)
    assert all(0.0 < t.release < 1200.0 for t in streamed)
    assert all(t.pickup_point == shift.scene.point(t.pickup) for t in streamed)


def test_stream_is_deterministic_per_seed() -> None:
    a = parse_shift(HEAD + ROBOTS + STREAM)
    assert parse_shift(HEAD + ROBOTS + STREAM) == a
    b = parse_shift(HEAD + ROBOTS + STREAM.replace("seed = 4", "seed = 5"))
    assert [t.release for t in a.tasks] != [t.release for t in b.tasks]


def test_stream_rate_statistics() -> None:
    """Over a long horizon the count is Poisson(rate * until / 3600): within 5 standard deviations
    for each of 8 seeds, and the pooled mean gap within 2 % of 3600 / rate; pickups are drawn
    uniformly (each of 4 labels within 5 sigma of its share) and never equal the drop."""
    scene = load_scene(WAREHOUSE)
    pickups = ("rack1-south", "rack2-south", "rack3-north", "station1")
    drops = ("station1", "station2")
    rate, until = 360.0, 100_000.0  # mean 10 000 tasks
    lam = rate * until / 3600.0
    gaps, counts = [], {p: 0 for p in pickups}
    for seed in range(8):
        tasks = stream_tasks(scene, rate, seed, pickups, drops, until)
        assert abs(len(tasks) - lam) <= 5.0 * math.sqrt(lam), (seed, len(tasks))
        releases = np.array([t.release for t in tasks])
        assert np.all(np.diff(releases) > 0) and releases[-1] < until
        gaps.append(np.diff(np.concatenate([[0.0], releases])))
        for t in tasks:
            counts[t.pickup] += 1
            assert t.drop != t.pickup
        station1 = [t for t in tasks if t.pickup == "station1"]
        assert all(t.drop == "station2" for t in station1)
    pooled = np.concatenate(gaps)
    assert pooled.mean() == pytest.approx(3600.0 / rate, rel=0.02)
    assert pooled.std() == pytest.approx(3600.0 / rate, rel=0.03)  # exponential: std = mean
    n = sum(counts.values())
    for c in counts.values():
        assert abs(c - n / 4) <= 5.0 * math.sqrt(n * 0.25 * 0.75)


def test_stream_count_fails_a_wrong_rate() -> None:
    """The statistics test can fail: a stream at 0.9 times the rate misses the 5-sigma band."""
    scene = load_scene(WAREHOUSE)
    lam = 360.0 * 100_000.0 / 3600.0
    n = len(stream_tasks(scene, 0.9 * 360.0, 0, ("rack1-south",), ("station1",), 100_000.0))
    assert abs(n - lam) > 5.0 * math.sqrt(lam)


def _tasks(*rows: str) -> str:
    return "".join(f"[[tasks]]\n{r}\n" for r in rows)


T1 = 'name = "t1"\npickup = "rack1-south"\ndrop = "station1"'
BAD = [
    (
        HEAD + '[[robots]]\nname = "a"\nstart = "dock1"\nroute = ["dock1", "dock2"]\n' + TASKS,
        "robots[1]",
        "both start and route",
    ),
    (
        HEAD + '[[robots]]\nname = "a"\nstart = "dock1"\n[[robots]]\nname = "b"\nroute = ["dock2", "dock5"]\n' + TASKS,
        "robots[2].route",
        "robots[1] has a start but this one a route",
    ),
    (
        HEAD + '[[robots]]\nname = "b"\nroute = ["dock2", "dock5"]\n[[robots]]\nname = "a"\nstart = "dock1"\n' + TASKS,
        "robots[2].start",
        "robots[1] has a route but this one a start",
    ),
    (HEAD + '[[robots]]\nname = "a"\nroute = ["dock2", "dock5"]\n' + TASKS, "tasks", "belongs to a shift"),
    (HEAD + 'dwell = 3\n[[robots]]\nname = "a"\nroute = ["dock2", "dock5"]\n', "dwell", "belongs to a shift"),
    (HEAD + '[[robots]]\nname = "a"\nroute = ["dock2", "dock5"]\n' + STREAM, "stream", "belongs to a shift"),
    (HEAD + ROBOTS, "tasks", "one or more [[tasks]] or a [stream]"),
    (HEAD + "dwell = -1\n" + ROBOTS + TASKS, "dwell", ">= 0"),
    (HEAD + "shift = 1\n" + ROBOTS + TASKS, "shift", "unknown key"),
    (HEAD + '[[robots]]\nname = "a"\nstart = "nowhere"\n' + TASKS, "robots[1].start", "unknown point 'nowhere'"),
    (HEAD + '[[robots]]\nname = "a"\nstart = [4, 4]\n' + TASKS, "robots[1].start", "expected a point name"),
    (HEAD + '[[robots]]\nname = "a"\nstart = "dock1"\ndepart = 3\n' + TASKS, "robots[1].depart", "unknown key"),
    (
        HEAD + '[[robots]]\nname = "a"\nstart = "dock1"\n[[robots]]\nname = "a"\nstart = "dock2"\n' + TASKS,
        "robots[2].name",
        "duplicate robot name",
    ),
    (
        HEAD + '[[robots]]\nname = "a"\nstart = "dock1"\n[[robots]]\nname = "b"\nstart = "dock1"\n' + TASKS,
        "robots[2].start",
        "start 0 apart, closer than the separation 6",
    ),
    (HEAD + ROBOTS + _tasks(T1, T1), "tasks[2].name", "duplicate task name 't1' (also tasks[1])"),
    (HEAD + ROBOTS + _tasks(T1 + "\nrelease = -0.5"), "tasks[1].release", ">= 0"),
    (HEAD + ROBOTS + _tasks(T1 + '\nrelease = "soon"'), "tasks[1].release", "expected a number"),
    (
        HEAD + ROBOTS + _tasks(T1.replace("rack1-south", "rack99-south")),
        "tasks[1].pickup",
        "unknown point 'rack99-south'",
    ),
    (HEAD + ROBOTS + _tasks(T1.replace("station1", "rack1-south")), "tasks[1].drop", "nothing to carry"),
    (HEAD + ROBOTS + _tasks('name = "t1"\npickup = "rack1-south"'), "tasks[1].drop", "missing"),
    (HEAD + ROBOTS + _tasks(T1 + "\nweight = 3"), "tasks[1].weight", "unknown key"),
    (HEAD + ROBOTS + _tasks(T1.replace('"t1"', '"t 1"')), "tasks[1].name", "letters"),
    (HEAD + "tasks = 3\n" + ROBOTS, "tasks", "expected [[tasks]] tables"),
    (
        HEAD + ROBOTS + _tasks('name = "s1"\npickup = "rack1-south"\ndrop = "station1"') + STREAM,
        "tasks[1].name",
        "also the stream's",
    ),
    (HEAD + ROBOTS + STREAM.replace("rate = 180.0", "rate = 0"), "stream.rate", "> 0"),
    (HEAD + ROBOTS + STREAM.replace("rate = 180.0", "rate = 1e6"), "stream.rate", "releases about"),
    (HEAD + ROBOTS + STREAM.replace("seed = 4", "seed = 1.5"), "stream.seed", "an integer >= 0"),
    (HEAD + ROBOTS + STREAM.replace("seed = 4", "seed = -1"), "stream.seed", "an integer >= 0"),
    (HEAD + ROBOTS + STREAM.replace("until = 1200.0", "until = 0"), "stream.until", "> 0"),
    (HEAD + ROBOTS + STREAM.replace("until = 1200.0\n", ""), "stream.until", "missing"),
    (HEAD + ROBOTS + STREAM + "burst = 2\n", "stream.burst", "unknown key"),
    (HEAD + ROBOTS + STREAM.replace('["rack*-*"]', '["shelf*"]'), "stream.pickups[1]", "matches no point"),
    (
        HEAD + ROBOTS + STREAM.replace('["rack*-*"]', '["rack1-south", "rack0-x"]'),
        "stream.pickups[2]",
        "unknown point 'rack0-x'",
    ),
    (HEAD + ROBOTS + STREAM.replace('["rack*-*"]', "[]"), "stream.pickups", "one or more"),
    (HEAD + ROBOTS + STREAM.replace('["rack*-*"]', "[3]"), "stream.pickups[1]", "a point name or a pattern"),
    (
        HEAD + ROBOTS + STREAM.replace('["rack*-*"]', '["station1"]').replace('["station*"]', '["station1"]'),
        "stream.drops",
        "pickup 'station1' has no drop other than itself",
    ),
    (HEAD + "stream = 3\n" + ROBOTS, "stream", "expected a table [stream]"),
]


@pytest.mark.parametrize(("text", "field", "detail"), BAD)
def test_each_error_is_one_line_naming_the_field(text: str, field: str, detail: str, tmp_path) -> None:
    path = tmp_path / "shift.toml"
    path.write_text(text.replace('scene = "warehouse-3x5"', f'scene = "{WAREHOUSE}"'))
    with pytest.raises(FleetError) as err:
        load_any(path)
    msg = str(err.value)
    assert "\n" not in msg and err.value.exit_code == EXIT_INPUT
    assert err.value.field == field and detail in msg, msg
    assert msg.startswith(str(path))


def test_route_fleets_keep_their_meaning(tmp_path) -> None:
    path = tmp_path / "f.toml"
    path.write_text(f'scene = "{WAREHOUSE}"\n[[robots]]\nname = "a"\nroute = ["dock1", "rack2-south"]\n')
    fleet = load_any(path)
    assert isinstance(fleet, Fleet) and fleet == load_fleet(path)
    with pytest.raises(FleetError, match="a shift's robots have a start"):
        load_shift(path)
    with pytest.raises(FleetError, match="this is a shift file") as err:
        parse_fleet(GOOD)
    assert err.value.field == "dwell"


def test_round_trip(tmp_path) -> None:
    """A shift written back as a file of listed tasks (its stream's tasks spelled out) loads equal,
    and load_any and load_shift agree."""
    shift = parse_shift(HEAD + "dwell = 2.5\n" + ROBOTS + TASKS + STREAM)
    lines = [f'scene = "{WAREHOUSE}"', f"dwell = {shift.dwell!r}", f"separation = {shift.separation!r}"]
    for r in shift.robots:
        lines += ["[[robots]]", f'name = "{r.name}"', f'start = "{r.start}"']
    for t in shift.tasks:
        lines += ["[[tasks]]", f'name = "{t.name.replace("s", "x", 1)}"', f'pickup = "{t.pickup}"']
        lines += [f'drop = "{t.drop}"', f"release = {t.release!r}"]
    path = tmp_path / "shift.toml"
    path.write_text("\n".join(lines) + "\n")
    back = load_shift(path)
    assert isinstance(load_any(path), Shift) and load_any(path) == back
    renamed = tuple(t.name.replace("s", "x", 1) for t in shift.tasks)
    assert tuple(t.name for t in back.tasks) == renamed
    assert [(t.pickup, t.drop, t.pickup_point, t.drop_point, t.release) for t in back.tasks] == [
        (t.pickup, t.drop, t.pickup_point, t.drop_point, t.release) for t in shift.tasks
    ]
    assert (back.scene, back.dwell, back.separation, back.robots) == (
        shift.scene,
        shift.dwell,
        shift.separation,
        shift.robots,
    )


def test_bundled_goal_shift() -> None:
    """scenes/warehouse-3x5.fleet.toml: the issue's goal shift, 12 robots on every other dock and
    60 tasks from rack faces to stations over 20 minutes."""
    shift = load_any(REPO / "scenes" / "warehouse-3x5.fleet.toml")
    assert isinstance(shift, Shift)
    assert shift.scene == load_scene(WAREHOUSE) and shift.dwell == 5.0
    assert [r.start for r in shift.robots] == [f"dock{2 * i + 1}" for i in range(12)]
    assert len(shift.tasks) == 60 and all(0.0 <= t.release < 1200.0 for t in shift.tasks)
    assert all(t.pickup.startswith("rack") and t.drop.startswith("station") for t in shift.tasks)
