"""Named points on the recording's map: every point drawn, labels thinned where they would pile up
(sim/recording/writer.py point_labels)."""

from __future__ import annotations

import math

from arcpath.planner.scene_io import load_scene
from arcpath.sim.recording.writer import LABEL_GAP, point_labels

from .common import REPO, seed_scene


def test_the_seed_floor_labels_every_point() -> None:
    scene = seed_scene()
    assert point_labels(scene) == [n for n, _ in scene.points]


def test_a_row_of_docks_shows_every_other_name_and_no_two_labels_crowd() -> None:
    scene = load_scene(REPO / "scenes" / "warehouse-3x5.toml")
    labels = point_labels(scene)
    assert len(labels) == len(scene.points)
    gap = LABEL_GAP * max(scene.bounds[2] - scene.bounds[0], scene.bounds[3] - scene.bounds[1])
    shown = [pt for (_, pt), lab in zip(scene.points, labels) if lab]
    assert all(math.dist(a, b) > gap for i, a in enumerate(shown) for b in shown[:i])
    docks = [lab for (n, _), lab in zip(scene.points, labels) if n.startswith("dock")]
    # docks 12 u apart, the gap 0.04 x 404 = 16.2 u: every other one is named
    assert docks[0] == "dock1" and docks[1] == "" and docks[2] == "dock3"
    # the pick faces (20 u apart across an aisle) and the stations keep every name
    assert all(lab for (n, _), lab in zip(scene.points, labels) if n.startswith(("rack", "station")))
