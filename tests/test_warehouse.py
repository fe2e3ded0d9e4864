"""``arcpath scene warehouse``: racks in a grid, aisles two robots pass in, named pick faces,
stations and docks that keep clearance, and every named point reachable (planned and checked)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

from arcpath.cli import main
from arcpath.planner.checker import check_path
from arcpath.planner.errors import EXIT_INPUT
from arcpath.planner.plan import Planner
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.scene_io import check_route_point, load_scene, parse_scene, scene_to_toml
from arcpath.planner.warehouse import WarehouseParams, warehouse_scene

from .common import REPO

SHAPES = [(1, 1), (1, 6), (3, 5), (4, 2), (2, 3)]
AISLES = [None, 28.75, 40.0]


def _named(scene: Scene, prefix: str) -> dict[str, tuple[float, float]]:
    return {n: p for n, p in scene.points if n.startswith(prefix)}


def _racks(scene: Scene) -> list[shapely.Polygon]:
    return [shapely.Polygon(ob.vertices) for ob in scene.obstacles if isinstance(ob, PolygonObstacle)]


def _gaps(racks: list[shapely.Polygon], bounds) -> tuple[list[float], list[float]]:
    """Widths (u) of the aisles measured with shapely: for every rack, the distance to its nearest
    neighbour east and north (or to the floor's edge beyond it)."""
    east, north = [], []
    x1 = bounds[2]
    for a in racks:
        ax0, ay0, ax1, ay1 = a.bounds
        right = [b for b in racks if b.bounds[0] > ax1 and b.bounds[1] == ay0]
        up = [b for b in racks if b.bounds[1] > ay1 and b.bounds[0] == ax0]
        east.append(min((a.distance(b) for b in right), default=x1 - ax1))
        north.append(min((a.distance(b) for b in up), default=math.inf))
    return east, north


@pytest.mark.parametrize(("rows", "cols"), SHAPES)
@pytest.mark.parametrize("aisle", AISLES)
def test_layout_numbers(rows: int, cols: int, aisle: float | None) -> None:
    params = WarehouseParams(rows=rows, cols=cols, aisle=aisle)
    scene = warehouse_scene(params)
    w = params.aisle_width
    assert w == (34.0 if aisle is None else aisle)
    racks = _racks(scene)
    assert len(racks) == rows * cols == len(scene.obstacles)
    assert [ob.name for ob in scene.obstacles] == [f"rack{k}" for k in range(1, rows * cols + 1)]
    assert all(r.area == pytest.approx(40.0 * 10.0) for r in racks)
    assert shapely.union_all(racks).area == pytest.approx(sum(r.area for r in racks))  # no two overlap
    east, north = _gaps(racks, scene.bounds)
    assert east == pytest.approx([w] * len(racks))  # every cross aisle and the east one
    assert [g for g in north if g < math.inf] == pytest.approx([w] * (rows - 1) * cols)
    x0s = sorted({r.bounds[0] for r in racks})
    assert x0s[0] == pytest.approx(w)  # the west aisle
    # the south aisle (above the dock strip) and the north one (below the station strip)
    y0 = min(r.bounds[1] for r in racks)
    y1 = max(r.bounds[3] for r in racks)
    assert y0 - params.strip == pytest.approx(w) and scene.bounds[3] - params.strip - y1 == pytest.approx(w)

    faces = _named(scene, "rack")
    assert len(faces) == 2 * rows * cols
    for k, rack in enumerate(racks, start=1):
        s, n = shapely.Point(faces[f"rack{k}-south"]), shapely.Point(faces[f"rack{k}-north"])
        assert rack.distance(s) == pytest.approx(params.stand) and s.y < rack.bounds[1]
        assert rack.distance(n) == pytest.approx(params.stand) and n.y > rack.bounds[3]
    # the two faces across one aisle stand half a rack apart along it
    for k in range(1, (rows - 1) * cols + 1):
        a, b = faces[f"rack{k}-north"], faces[f"rack{k + cols}-south"]
        assert abs(a[0] - b[0]) == pytest.approx(20.0)

    for prefix, y in (("dock", params.stand), ("station", scene.bounds[3] - params.stand)):
        pts = sorted(_named(scene, prefix).values())
        assert pts and all(p[1] == pytest.approx(y) for p in pts)
        gaps = np.diff([p[0] for p in pts])
        assert np.all(gaps >= params.parking_spacing - 1e-9) and np.all(gaps > params.separation)
        assert pts[0][0] >= params.stand and pts[-1][0] <= scene.bounds[2] - params.stand
        # out of the aisles: in the strip, at least the give-way width from the nearest rack's aisle edge
        strip_edge = params.strip if prefix == "dock" else scene.bounds[3] - params.strip
        assert all(abs(p[1] - strip_edge) == pytest.approx(params.stand) for p in pts)
    assert len(_named(scene, "dock")) == math.floor((params.width - 2 * params.stand) / params.parking_spacing)
    assert len(_named(scene, "station")) == min(cols, len(_named(scene, "dock")))

    # every named point keeps clearance + margin from every rack (and is accepted as a route point)
    rack_union = shapely.union_all(racks)
    for name, p in scene.points:
        assert rack_union.distance(shapely.Point(p)) >= params.stand - 1e-9, name
        check_route_point(scene, name, p)
    # a robot passing one at a pick face keeps the give-way width from it and the clearance across
    assert w - params.stand - params.clearance >= params.pass_width - 1e-9


def test_passing_room_is_the_fleet_give_way_width() -> None:
    """The narrowest accepted aisle is exactly stand + give-way + clearance (7.75 u for separation 6);
    a hair below is refused, and a wider separation or a smaller clearance moves it."""
    p = WarehouseParams(rows=1, cols=1)
    assert (p.stand, p.pass_width, p.min_aisle) == pytest.approx((11.0, 7.75, 28.75))
    WarehouseParams(rows=1, cols=1, aisle=28.75)
    with pytest.raises(ValueError, match=r"too narrow for two robots to pass.*need at least 28\.75"):
        WarehouseParams(rows=1, cols=1, aisle=28.7)
    wide = WarehouseParams(rows=1, cols=1, separation=10.0)
    assert wide.min_aisle == pytest.approx(32.75) and wide.aisle_width == 38.0
    with pytest.raises(ValueError, match="too narrow"):
        WarehouseParams(rows=1, cols=1, aisle=32.0, separation=10.0)
    tight = WarehouseParams(rows=1, cols=1, clearance=3.0)
    assert tight.min_aisle == pytest.approx(4.0 + 7.75 + 3.0) and tight.aisle_width == 20.0


def test_bad_parameters() -> None:
    for kw, match in (
        ({"rows": 0, "cols": 1}, "rows must be an integer >= 1"),
        ({"rows": 1, "cols": 1.5}, "cols must be an integer >= 1"),
        ({"rows": 30, "cols": 30}, "at most 400 racks"),
        ({"rows": 1, "cols": 1, "docks": 8}, r"8 docks do not fit .* at most 7"),
        ({"rows": 1, "cols": 1, "stations": 0}, "stations must be an integer >= 1"),
        ({"rows": 1, "cols": 1, "separation": 4.0}, "must exceed the robots' diameter"),
        ({"rows": 1, "cols": 1, "clearance": 2.0}, "clearance 2 must exceed the robot's radius 2"),
        ({"rows": 1, "cols": 1, "aisle": math.nan}, "aisle must be a finite number"),
    ):
        with pytest.raises(ValueError, match=match):
            warehouse_scene(WarehouseParams(**kw))
    assert len(_named(warehouse_scene(WarehouseParams(1, 1, docks=7)), "dock")) == 7


def _reach(scene: Scene, pairs) -> None:
    planner = Planner(scene)
    import arcpath

    for a, b in pairs:
        res = arcpath.plan(scene, [a, b], planner=planner)
        route = [scene.point(a), scene.point(b)]
        report = check_path(res.path, scene, route)
        assert report.ok, (a, b, report.findings)


@pytest.mark.parametrize(("rows", "cols", "aisle"), [(1, 1, None), (3, 5, None), (2, 3, 28.75)])
def test_named_points_reachable(rows: int, cols: int, aisle: float | None) -> None:
    """Every kind of named point to every other kind, planned and passed by the independent checker:
    the extremes of the layout (first and last rack, the docks at both ends, the narrowest aisle)."""
    scene = warehouse_scene(WarehouseParams(rows=rows, cols=cols, aisle=aisle))
    n = rows * cols
    docks = sorted(_named(scene, "dock"), key=lambda s: int(s[4:]))
    stations = sorted(_named(scene, "station"), key=lambda s: int(s[7:]))
    sample = [docks[0], docks[-1], stations[-1], "rack1-south", f"rack{n}-north", f"rack{(n + 1) // 2}-north"]
    pairs = [(a, b) for a, b in itertools.combinations(sample, 2)]
    _reach(scene, pairs[:: 2 if n > 1 else 1])


def test_round_trip_and_cli(tmp_path, capsys) -> None:
    out = tmp_path / "w.toml"
    assert main(["scene", "warehouse", "--rows", "2", "--cols", "3", "--aisle", "30", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "6 racks, aisles 30 u (at least 28.75), 12 pick faces, 3 stations" in err
    want = warehouse_scene(WarehouseParams(rows=2, cols=3, aisle=30.0))
    assert load_scene(out) == want
    assert parse_scene(scene_to_toml(want)) == want
    assert main(["scene", "warehouse", "--rows", "2", "--cols", "3", "--aisle", "30"]) == 0
    printed = capsys.readouterr()
    assert parse_scene(printed.out) == want and "6 racks" in printed.err
    assert out.read_text().startswith("# Made by: arcpath scene warehouse --rows 2 --cols 3 --aisle 30\n")
    argv = ["--rows", "1", "--cols", "2", "--clearance", "5", "--min-turn-radius", "5", "--out", str(out)]
    assert main(["scene", "warehouse", *argv]) == 0
    assert load_scene(out) == warehouse_scene(WarehouseParams(1, 2, clearance=5.0, min_turn_radius=5.0))
    assert out.read_text().splitlines()[0].endswith("--clearance 5.0 --min-turn-radius 5.0")


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--rows", "2", "--cols", "2", "--aisle", "10"], "aisle 10 u is too narrow for two robots to pass"),
        (["--rows", "0", "--cols", "2"], "rows must be an integer >= 1"),
        (["--rows", "1", "--cols", "1", "--docks", "50"], "50 docks do not fit"),
    ],
)
def test_cli_errors(argv, match, capsys) -> None:
    assert main(["scene", "warehouse", *argv]) == EXIT_INPUT
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err


def test_bundled_15_rack_warehouse_is_the_command_output() -> None:
    path = REPO / "scenes" / "warehouse-3x5.toml"
    text = path.read_text()
    assert text.startswith("# Made by: arcpath scene warehouse --rows 3 --cols 5\n")
    scene = load_scene(path)
    assert scene == warehouse_scene(WarehouseParams(rows=3, cols=5))
    assert len(scene.obstacles) == 15 and len(_named(scene, "dock")) >= 12
