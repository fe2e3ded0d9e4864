"""The shift's recording (sim/recording/shift.py), read back from the file.

The planned-breakdown crossing of tests/shift_cases.py: robot ``a`` picks up,
breaks down for 20 s on its way to the drop and goes on; ``b`` passes after
the repair. The recording must show each robot's task as its label, loaded /
empty / broken as its disc's colour at the right times, the queue of open
tasks (counts and names) against a count from the task times, and the
pickups, drops and the breakdown as events.
"""

from __future__ import annotations

import numpy as np
import pytest

from arcpath.planner.plan import Planner
from arcpath.sim.recording import read_recording
from arcpath.sim.recording.shift import SHIFT_VIEW_NAMES, record_shift
from arcpath.sim.recording.style import BROKEN, EMPTY, LOADED
from arcpath.sim.shift import simulate_shift

from .shift_cases import OPEN, crossing

pytestmark = pytest.mark.usefixtures("private_home")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    plan = crossing(Planner(OPEN), planned=True)
    run = simulate_shift(plan)
    assert run.clean and run.completed == 2
    path = record_shift(tmp_path_factory.mktemp("shift") / "crossing.rrd", plan, run)
    return plan, run, read_recording(path)


def _rgba(packed: int) -> tuple[int, int, int, int]:
    return ((packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255, packed & 255)


def _latest(t: np.ndarray, values: list, at: float):
    """The value of a temporal component at time ``at`` (s): its last row at or before it."""
    k = int(np.searchsorted(t, at, side="right")) - 1
    assert k >= 0
    return values[k]


def test_views_and_positions(recorded):
    _, run, rec = recorded
    assert sorted(v[1] for v in rec.views) == sorted(SHIFT_VIEW_NAMES)
    for r in run.robots:
        t, xy = rec.positions(f"world/robots/{r.name}")
        np.testing.assert_allclose(t, r.trace["t"], atol=1e-9)
        np.testing.assert_allclose(xy, np.column_stack([r.trace["x"], r.trace["y"]]), atol=1e-3)


def test_colour_and_label_say_loaded_empty_or_broken(recorded):
    _, run, rec = recorded
    a = run.robots[0]
    task = run.tasks[0]
    at, end = a.breakdowns[0]
    t, _, colors = rec.column("world/robots/a", "Points3D:colors")
    tl, _, labels = rec.column("world/robots/a", "Points3D:labels")
    colors, labels = [_rgba(c) for c in colors.to_pylist()], labels.to_pylist()
    # a witness from the task's times and the breakdown: empty before the pickup's dwell ends,
    # loaded after it, broken in the breakdown, loaded again until the drop's dwell ends, then empty
    for when, colour, label in (
        (task.picked - 0.5, EMPTY, "a: ta"),
        (task.picked + 0.5, LOADED, "a: ta"),
        (0.5 * (at + end), BROKEN, "a: BROKEN (ta)"),
        (end + 1.0, LOADED, "a: ta"),
        (task.dropped + 0.5, EMPTY, "a: ta"),
    ):
        assert _latest(t, colors, when) == colour, when
        assert _latest(tl, labels, when) == label, when
    assert len({EMPTY, LOADED, BROKEN}) == 3


def test_queue_counts_and_names_follow_the_task_times(recorded):
    _, run, rec = recorded
    t, opens = rec.scalars("metrics/queue/open")
    _, carried = rec.scalars("metrics/queue/carried")
    td, _, docs_arrow = rec.column("shift/queue", "TextDocument:text")
    docs = docs_arrow.to_pylist()
    for when in np.linspace(0.0, run.end, 41):
        want_open = [x.name for x in run.tasks if x.release <= when and not (x.picked is not None and x.picked <= when)]
        want_carried = sum(1 for x in run.tasks if x.picked is not None and x.picked <= when < (x.dropped or np.inf))
        assert _latest(t, opens.tolist(), when) == len(want_open), when
        assert _latest(t, carried.tolist(), when) == want_carried, when
        doc = _latest(td, docs, when)
        assert doc.startswith(f"# Open tasks: {len(want_open)}\n")
        assert all(name in doc for name in want_open)


def test_pickups_drops_and_the_breakdown_are_events(recorded):
    _, run, rec = recorded
    rows = rec.texts("events")
    a = run.robots[0]
    at, end = a.breakdowns[0]
    for task in run.tasks:
        picked = [r for r in rows if r.text.startswith(f"{task.robot}: picked {task.name} ")]
        dropped = [r for r in rows if r.text.startswith(f"{task.robot}: dropped {task.name} ")]
        assert len(picked) == len(dropped) == 1
        assert picked[0].t == pytest.approx(task.picked, abs=1e-6) and picked[0].level == "INFO"
        assert dropped[0].t == pytest.approx(task.dropped, abs=1e-6)
    broken = [r for r in rows if r.text.startswith("a: breakdown")]
    assert len(broken) == 1 and broken[0].level == "WARN" and broken[0].t == pytest.approx(at, abs=1 / 60)
    assert f"stands until t={end:.2f} s" in broken[0].text
    _, _, marks = rec.column("world/events", "Points3D:labels")
    assert "breakdown" in marks.to_pylist()
    _, _, summary = rec.column("shift/summary", "TextDocument:text")
    text = summary.to_pylist()[-1]
    assert "done: 2 of 2" in text and "breakdown: a from" in text


def test_the_queue_plot_fits_the_largest_count(recorded):
    _, _, rec = recorded
    _, opens = rec.scalars("metrics/queue/open")
    _, carried = rec.scalars("metrics/queue/carried")
    peak = max(opens.max(), carried.max())
    ((lo, hi),) = rec.view_settings["Task queue"]["ScalarAxis:range"]
    # from the largest count, not the number of tasks (a shift of hundreds of tasks queues a few)
    assert lo <= 0.0 and hi == pytest.approx(1.1 * peak)
