"""Naming a shift's points on a grid nobody here made (arcpath/interop/grid_points.py): the MovingAI
``warehouse-10-20-10-2-1.map`` imported by ``arcpath scene import``, its pick faces, docks and stations
checked cell by cell against the grid and by shapely against the scene, and planned between."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree

import arcpath
from arcpath.cli import main
from arcpath.interop.grid_points import GridPointParams, name_grid_points, with_grid_points
from arcpath.interop.movingai import parse_movingai, read_movingai
from arcpath.interop.scene_import import ImportParams, import_map
from arcpath.planner.checker import check_path
from arcpath.planner.errors import EXIT_INPUT
from arcpath.planner.plan import Planner
from arcpath.planner.scene_io import load_scene

from .common import REPO

MAP = REPO / "tests" / "data" / "maps" / "movingai" / "warehouse-10-20-10-2-1.map"
CELL = 2.0


@pytest.fixture(scope="module")
def imported():
    res = import_map(MAP, ImportParams(cell=CELL))
    grid = read_movingai(MAP, CELL)
    scene, named = with_grid_points(res.scene, grid)
    return grid, scene, named


def _cell_of(grid, p) -> tuple[int, int]:
    rows = grid.blocked.shape[0]
    c = int((p[0] - grid.origin[0]) / grid.cell)
    r = rows - 1 - int((p[1] - grid.origin[1]) / grid.cell)
    return r, c


def test_counts_and_what_each_point_is_next_to(imported) -> None:
    """Independent witnesses on the grid itself: a face shares a side with a shelf cell (a blocked
    cell not on the map's outer ring), a dock or station has no shelf cell among its 8 neighbours,
    and every point is at a free cell's centre; enough docks for the 100-robot bench."""
    grid, scene, named = imported
    b = grid.blocked
    rows = b.shape[0]
    ring = np.zeros_like(b)
    ring[0, :] = ring[-1, :] = ring[:, 0] = ring[:, -1] = True
    shelf = b & ~ring  # on this map the walls are exactly the outer ring
    assert named.shelves == 200
    assert len(named.docks) >= 100 and len(named.stations) >= 20 and len(named.faces) >= 1000
    for name, p in named.points:
        r, c = _cell_of(grid, p)
        assert not b[r, c], name
        assert p == (grid.origin[0] + (c + 0.5) * CELL, grid.origin[1] + (rows - 1 - r + 0.5) * CELL)
        side = [shelf[r + dr, c + dc] for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        around = shelf[r - 1 : r + 2, c - 1 : c + 2]
        if name.startswith("shelf"):
            assert any(side), name
        else:
            assert not around.any(), name
    # docks in the west open area, stations in the east one along its walls
    assert max(p[0] for _, p in named.docks) < 26 * CELL
    assert min(p[0] for _, p in named.stations) > 135 * CELL
    for _, p in named.stations:
        r, c = _cell_of(grid, p)
        assert ring[r - 1 : r + 2, c - 1 : c + 2].any()  # beside the wall
    names = [n for n, _ in named.points]
    assert len(names) == len(set(names)) and names == [n for n, _ in scene.points]


def test_spacing_and_clearance(imported) -> None:
    _, scene, named = imported
    params = GridPointParams()
    for group, spacing in ((named.faces, params.face_spacing), (named.docks, params.dock_spacing)):
        pts = np.array([p for _, p in group])
        d, _ = cKDTree(pts).query(pts, k=2)
        assert d[:, 1].min() >= spacing * CELL - 1e-9
    pts = np.array([p for _, p in named.stations])
    d, _ = cKDTree(pts).query(pts, k=2)
    assert d[:, 1].min() >= params.station_spacing * CELL - 1e-9
    # parked robots at the docks keep more than the fleet's default separation (2 * radius + 2) apart
    assert params.dock_spacing * CELL > 2 * scene.robot.radius + 2
    # clearance, measured by shapely against the traced obstacles
    union = shapely.union_all([shapely.Polygon(ob.vertices) for ob in scene.obstacles])
    gaps = shapely.distance(union.boundary, shapely.points([p for _, p in named.points]))
    inside = shapely.contains(union, shapely.points([p for _, p in named.points]))
    assert not inside.any() and gaps.min() >= scene.clearance
    assert gaps.min() == pytest.approx(0.5 * CELL)  # a cell centre beside a blocked cell


def test_deterministic_and_thinned_in_order(imported) -> None:
    grid, scene, named = imported
    again = name_grid_points(read_movingai(MAP, CELL), scene)
    assert again == named
    few = name_grid_points(grid, scene, GridPointParams(docks=5, stations=3))
    assert few.docks == named.docks[:5] and few.stations == named.stations[:3] and few.faces == named.faces
    sparse = name_grid_points(grid, scene, GridPointParams(face_spacing=5.0))
    assert len(sparse.faces) < len(named.faces) / 2
    with pytest.raises(ValueError, match="face_spacing must be"):
        GridPointParams(face_spacing=0.5)


def test_unreachable_pocket_gets_no_points() -> None:
    """A free pocket walled in by a shelf is off the floor: no point is named in it."""
    rows = ["@@@@@@@@@@@@", "@..........@", "@..@@@@....@", "@..@..@....@", "@..@@@@....@", "@..........@"]
    rows.append("@@@@@@@@@@@@")
    grid = parse_movingai(f"type octile\nheight {len(rows)}\nwidth 12\nmap\n" + "\n".join(rows) + "\n")
    got = name_grid_points(grid)
    pocket = {(4.5, 3.5), (5.5, 3.5)}
    assert got.faces and not pocket & {p for _, p in got.points}
    assert got.shelves == 1


def test_plans_between_named_points(imported) -> None:
    """Docks to faces to stations, planned on the imported floor and passed by the checker (the
    first and last dock, face and station; corner to corner trips take seconds, so none here)."""
    _, scene, named = imported
    planner = Planner(scene)
    faces = [n for n, _ in named.faces]
    mid = faces[len(faces) // 2]
    pairs = [("dock1", faces[0]), (named.docks[-1][0], mid), (mid, "station1"), (faces[-1], named.stations[-1][0])]
    pairs.append(("station1", faces[0]))
    for a, b in pairs:
        res = arcpath.plan(scene, [a, b], planner=planner)
        report = check_path(res.path, scene, [scene.point(a), scene.point(b)])
        assert report.ok, (a, b, report.findings)


def test_cli_names_points(tmp_path, capsys) -> None:
    out = tmp_path / "w.toml"
    assert main(["scene", "import", str(MAP), "--cell", "2", "--name-points", "--out", str(out)]) == 0
    assert "named " in capsys.readouterr().err
    back = load_scene(out)
    want = with_grid_points(import_map(MAP, ImportParams(cell=CELL)).scene, read_movingai(MAP, CELL))[0]
    assert back == want
    dxf = tmp_path / "x.dxf"
    dxf.write_text("0\nEOF\n")
    assert main(["scene", "import", str(dxf), "--name-points", "--out", str(tmp_path / "d.toml")]) == EXIT_INPUT
    assert "--name-points applies to grid maps" in capsys.readouterr().err
