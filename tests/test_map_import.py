"""``arcpath scene import``: floor maps (ROS map_server, MovingAI, DXF) become scenes.

The contract is checked against witnesses that are not the tracing code:
shapely point-in-polygon of every blocked cell's centre and (just inside)
corners, shapely's union of the cells' squares, Pillow's PGM reader, and
map_server's per-pixel rule written out pixel by pixel below.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from arcpath.cli import main
from arcpath.interop.errors import MapError
from arcpath.interop.movingai import parse_movingai, read_movingai
from arcpath.interop.pgm import parse_pgm
from arcpath.interop.ros_map import classify, read_ros_map
from arcpath.interop.scene_import import ImportParams, import_map
from arcpath.interop.trace import Grid, TraceParams, fill_pinches, split_holes, trace_grid
from arcpath.planner.errors import EXIT_INPUT
from arcpath.planner.scene import CircleObstacle, PolygonObstacle
from arcpath.planner.scene_io import load_scene

from .common import REPO

MAPS = REPO / "tests" / "data" / "maps"
TB3 = MAPS / "turtlebot3" / "map.yaml"
WAREHOUSE = MAPS / "movingai" / "warehouse-10-20-10-2-1.map"
#: How far inside a cell its corners are probed (u): clear of float round-off in x0 + c * cell.
INSET = 1e-6


def blocked_probes(grid: Grid) -> np.ndarray:
    """Shapely points at every blocked cell's centre and just inside its four corners."""
    rows, _cols = grid.blocked.shape
    r, c = np.nonzero(grid.blocked)
    x0, y0 = grid.origin
    s = grid.cell
    left = x0 + c * s
    bottom = y0 + (rows - 1 - r) * s
    pts = []
    for fx, fy in ((0.5, 0.5), (INSET, INSET), (1 - INSET, INSET), (INSET, 1 - INSET), (1 - INSET, 1 - INSET)):
        pts.append(shapely.points(left + fx * s, bottom + fy * s))
    return np.concatenate(pts)


def cell_union(grid: Grid) -> shapely.Geometry:
    """The blocked cells' squares, united by shapely."""
    rows, _ = grid.blocked.shape
    r, c = np.nonzero(grid.blocked)
    x0, y0 = grid.origin
    s = grid.cell
    boxes = shapely.box(x0 + c * s, y0 + (rows - 1 - r) * s, x0 + (c + 1) * s, y0 + (rows - r) * s)
    return shapely.union_all(boxes)


def check_traced(grid: Grid, params: TraceParams = TraceParams()) -> None:
    """The import's contract on one grid, against shapely."""
    t = trace_grid(grid, params)
    polys = [shapely.Polygon(o) for o in t.outlines]
    assert all(p.is_valid and len(p.interiors) == 0 for p in polys)
    assert all(len(o) <= params.max_vertices for o in t.outlines)
    union = shapely.union_all(polys)
    # Conservative: every blocked cell lies inside the obstacles.
    probes = blocked_probes(grid)
    assert shapely.covers(union, probes).all()
    # No two obstacles overlap (touching along a cut is allowed).
    assert union.area == pytest.approx(sum(p.area for p in polys), rel=1e-12, abs=1e-9)
    # The area added: the filled corner contacts plus at most max_area_added of the rest.
    cell_area = grid.cell**2
    assert union.area >= t.cells * cell_area - 1e-9
    assert union.area <= (t.cells + t.filled) * cell_area * (1 + params.max_area_added) + 1e-9
    assert t.area_added == pytest.approx(union.area - t.cells * cell_area, abs=1e-6 * cell_area)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("density", [0.08, 0.3, 0.55])
def test_random_maps_every_blocked_cell_covered(seed: int, density: float) -> None:
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(8, 40)), int(rng.integers(8, 40))
    blocked = rng.random((rows, cols)) < density
    check_traced(Grid(blocked, (float(rng.uniform(-50, 50)), float(rng.uniform(-50, 50))), float(rng.uniform(0.05, 3))))


@pytest.mark.parametrize("seed", range(4))
def test_blob_maps_with_small_vertex_limit(seed: int) -> None:
    """Smooth blobs (long staircases that simplify) and pieces cut to 40 corners."""
    rng = np.random.default_rng(100 + seed)
    yy, xx = np.mgrid[0:60, 0:70]
    field = np.zeros((60, 70))
    for _ in range(6):
        cx, cy, r = rng.uniform(0, 70), rng.uniform(0, 60), rng.uniform(4, 14)
        field += np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / r**2)
    blocked = field > 0.5
    check_traced(Grid(blocked, (0.0, 0.0), 0.05), TraceParams(max_vertices=40))
    check_traced(Grid(blocked), TraceParams(max_area_added=0.2))


def rooms(n: int, wall: int, size: int) -> np.ndarray:
    """``n`` x ``n`` rooms of ``size`` cells inside walls ``wall`` cells thick,
    with a pillar ring (a region with a hole) and an island in the middle room."""
    side = n * (size + wall) + wall
    b = np.ones((side, side), dtype=bool)
    for i in range(n):
        for j in range(n):
            r0 = wall + i * (size + wall)
            c0 = wall + j * (size + wall)
            b[r0 : r0 + size, c0 : c0 + size] = False
    m = wall + (n // 2) * (size + wall) + size // 2
    b[m - 4 : m + 5, m - 4 : m + 5] = True  # a rack ring in the middle room ...
    b[m - 2 : m + 3, m - 2 : m + 3] = False
    b[m, m] = True  # ... with an island inside
    return b


def test_maps_with_holes_keep_the_inside_free() -> None:
    b = rooms(3, 2, 14)
    grid = Grid(b, (0.0, 0.0), 1.0)
    check_traced(grid)
    t = trace_grid(grid)
    assert t.holes == 9 + 1  # nine rooms and the ring's inside
    assert t.regions == 3  # the walls, the ring, the island
    union = shapely.union_all([shapely.Polygon(o) for o in t.outlines])
    rows = b.shape[0]
    # Every free cell more than a cell away from a blocked one stays free (the
    # simplification moves boundaries by at most a cell).
    from scipy import ndimage

    deep = ~ndimage.binary_dilation(b, structure=np.ones((3, 3), dtype=bool))
    r, c = np.nonzero(deep)
    assert r.size > 1000
    assert not shapely.intersects(union, shapely.points(c + 0.5, rows - 1 - r + 0.5)).any()
    # A route point in a room is accepted: the free space inside is a floor.
    res = import_map_grid(b, points=(("A", (2 + 7.0, rows - 2 - 7.0)),))
    assert res.scene.point("A") == (9.0, rows - 9.0)


def import_map_grid(blocked: np.ndarray, **kw):
    """``import_map`` of a MovingAI file written from ``blocked``."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        path = f"{d}/g.map"
        rows = ["".join("@" if v else "." for v in row) for row in blocked]
        with open(path, "w") as fh:
            fh.write(
                f"type octile\nheight {blocked.shape[0]}\nwidth {blocked.shape[1]}\nmap\n" + "\n".join(rows) + "\n"
            )
        return import_map(path, ImportParams(**kw))


def test_tracing_is_exact_before_simplification() -> None:
    """With no area allowed, the obstacles are exactly the blocked (and filled) cells."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        blocked = rng.random((25, 31)) < 0.4
        grid = Grid(blocked, (1.5, -2.0), 0.5)
        t = trace_grid(grid, TraceParams(max_area_added=0.0))
        union = shapely.union_all([shapely.Polygon(o) for o in t.outlines])
        filled = Grid(fill_pinches(blocked[::-1])[::-1], grid.origin, grid.cell)
        assert union.symmetric_difference(cell_union(filled)).area == pytest.approx(0.0, abs=1e-9)


def test_pinches_are_filled() -> None:
    b = np.array([[1, 0], [0, 1]], dtype=bool)
    f = fill_pinches(b)
    assert f.sum() == 3 and (f >= b).all()
    t = trace_grid(Grid(b))
    assert (t.cells, t.filled, t.regions, len(t.outlines)) == (2, 1, 1, 1)


def test_split_holes_general_polygon() -> None:
    outer = shapely.Polygon([(0, 0), (10, 0), (10, 7), (0, 7)])
    holes = [shapely.Point(2.5, 3.5).buffer(1.2), shapely.box(6, 1, 8, 6)]
    poly = outer.difference(shapely.union_all(holes))
    parts = split_holes(poly)
    assert all(len(p.interiors) == 0 and p.is_valid for p in parts)
    assert shapely.union_all(parts).symmetric_difference(poly).area == pytest.approx(0.0, abs=1e-9)
    assert sum(p.area for p in parts) == pytest.approx(poly.area)


# --------------------------------------------------------------------------
# ROS map_server
# --------------------------------------------------------------------------


def map_server_value(
    ch: list[float], alpha: float | None, maxval: int, mode: str, negate: bool, occ_t: float, free_t: float
) -> int:
    """nav2_map_server's rule for one pixel, written out (the witness)."""
    channels = list(ch) * 3 if len(ch) == 1 else list(ch)
    if mode == "trinary" and alpha is not None:
        channels.append(alpha)
    shade = (sum(channels) / len(channels)) / maxval
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        if occ_t < occ:
            return 100
        if occ < free_t:
            return 0
        return -1
    if mode == "scale":
        if alpha is not None and alpha != maxval:
            return -1
        if occ_t < occ:
            return 100
        if occ < free_t:
            return 0
        return int(np.rint((occ - free_t) / (occ_t - free_t) * 100.0))
    pct = round(shade * 255)
    return pct if 0 <= pct <= 100 else -1


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [False, True])
@pytest.mark.parametrize("kind", ["grey", "rgba"])
def test_classify_as_map_server(mode: str, negate: bool, kind: str) -> None:
    rng = np.random.default_rng(hash((mode, negate, kind)) % 2**32)
    k = 1 if kind == "grey" else 3
    img = rng.integers(0, 256, size=(6, 7, k))
    alpha = rng.choice([0, 128, 255], size=(6, 7)) if kind == "rgba" else None
    for occ_t, free_t in ((0.65, 0.196), (0.9, 0.1), (0.5, 0.49)):
        got = classify(img, 255, alpha, mode=mode, negate=negate, occupied_thresh=occ_t, free_thresh=free_t)
        for r in range(6):
            for c in range(7):
                a = None if alpha is None else float(alpha[r, c])
                want = map_server_value([float(v) for v in img[r, c]], a, 255, mode, negate, occ_t, free_t)
                assert got[r, c] == want, (r, c, img[r, c], a)


def write_map(tmp_path, pixels: np.ndarray, **yaml_keys) -> str:
    h, w = pixels.shape
    (tmp_path / "m.pgm").write_bytes(f"P5\n# test\n{w} {h}\n255\n".encode() + pixels.astype(np.uint8).tobytes())
    keys = {
        "image": "m.pgm",
        "resolution": 0.5,
        "origin": "[-1.0, 2.0, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    keys.update(yaml_keys)
    text = "".join(f"{k}: {v}\n" for k, v in keys.items() if v is not None)
    (tmp_path / "m.yaml").write_text(text)
    return str(tmp_path / "m.yaml")


def test_ros_coordinates_top_row_is_largest_y(tmp_path) -> None:
    px = np.full((3, 4), 254)
    px[0, 0] = 0  # top-left pixel occupied
    px[2, 3] = 205  # bottom-right unknown
    path = write_map(tmp_path, px)
    res = import_map(path)
    assert res.scene.bounds == (-1.0, 2.0, 1.0, 3.5)
    assert res.scene.meters_per_unit == 1.0
    boxes = sorted(shapely.Polygon(ob.vertices).bounds for ob in res.scene.obstacles)
    assert boxes == [(-1.0, 3.0, -0.5, 3.5), (0.5, 2.0, 1.0, 2.5)]
    free = import_map(path, ImportParams(unknown="free"))
    assert [shapely.Polygon(ob.vertices).bounds for ob in free.scene.obstacles] == [(-1.0, 3.0, -0.5, 3.5)]


@pytest.mark.parametrize("yaw", [0.3, -2.0, math.pi / 2])
def test_ros_yaw_turns_the_map_about_its_origin(tmp_path, yaw: float) -> None:
    rng = np.random.default_rng(5)
    px = rng.choice([0, 205, 254], size=(9, 12), p=[0.2, 0.1, 0.7])
    path = write_map(tmp_path, px, origin=f"[-1.0, 2.0, {yaw!r}]")
    plain = read_ros_map(path).grid()
    res = import_map(path)
    polys = [shapely.Polygon(ob.vertices) for ob in res.scene.obstacles]
    assert all(p.is_valid for p in polys)
    union = shapely.union_all(polys)
    # Every blocked cell's probes, turned about the origin (-1, 2) by the witness's own rotation.
    pts = shapely.get_coordinates(blocked_probes(plain)) - (-1.0, 2.0)
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    turned = pts @ rot.T + (-1.0, 2.0)
    assert shapely.covers(union, shapely.points(turned)).all()
    # The bounds hold the turned map; what of them is not map is an obstacle (unknown).
    corners = np.array([[0, 0], [6, 0], [6, 4.5], [0, 4.5]]) @ rot.T + (-1.0, 2.0)
    assert res.scene.bounds == pytest.approx((*corners.min(axis=0), *corners.max(axis=0)))
    box = shapely.box(*res.scene.bounds)
    outside = box.difference(shapely.Polygon(corners))
    assert union.covers(outside.buffer(-1e-6)) or outside.area < 1e-9
    free = import_map(path, ImportParams(unknown="free"))
    assert free.cells < res.cells  # the unknown cells are free now


def test_pgm_reader_matches_pillow(tmp_path) -> None:
    from PIL import Image

    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, size=(9, 13)).astype(np.uint8)
    p5 = b"P5 # a comment\n13 9\n# another\n255\n" + img.tobytes()
    p2 = ("P2\n13 9\n255\n" + "\n".join(" ".join(str(v) for v in row) for row in img) + "\n").encode()
    (tmp_path / "a.pgm").write_bytes(p5)
    witness = np.asarray(Image.open(tmp_path / "a.pgm"))
    for data in (p5, p2):
        got, maxval = parse_pgm(data)
        assert maxval == 255 and np.array_equal(got, witness)
    wide = rng.integers(0, 65536, size=(4, 5)).astype(">u2")
    got, maxval = parse_pgm(b"P5 5 4 65535\n" + wide.tobytes())
    assert maxval == 65535 and np.array_equal(got, wide.astype(np.uint16))
    with pytest.raises(MapError, match="truncated"):
        parse_pgm(p5[:-1])


def test_turtlebot3_map(tmp_path) -> None:
    """The TurtleBot3 world (SLAM-made, 384 x 384 cells of 5 cm): covered, and a plan across it."""
    import arcpath

    grid = read_ros_map(TB3).grid()
    check_traced(grid)
    res = import_map(TB3, ImportParams(clearance=0.1, points=(("A", (-1.8, -0.5)), ("B", (1.8, 0.5)))))
    assert res.cells == int(grid.blocked.sum()) and res.holes >= 1
    assert res.area_added_fraction < 0.01
    plan = arcpath.plan(res.scene, ["A", "B"])
    assert 3.6 < plan.length < 4.5


def test_movingai_warehouse() -> None:
    grid = read_movingai(WAREHOUSE, cell=2.0)
    check_traced(grid)
    res = import_map(WAREHOUSE, ImportParams(cell=2.0))
    # 200 shelves of 10 x 2 cells and the border ring, cut into two pieces.
    assert (res.cells, res.obstacles, res.holes, res.area_added) == (4444, 202, 1, 0.0)
    assert res.scene.bounds == (0.0, 0.0, 322.0, 126.0)
    assert res.scene.clearance == pytest.approx(0.8)


def test_movingai_bad_input() -> None:
    with pytest.raises(MapError, match="unknown cell 'x'"):
        parse_movingai("type octile\nheight 1\nwidth 2\nmap\n.x\n")
    with pytest.raises(MapError, match="truncated"):
        parse_movingai("type octile\nheight 3\nwidth 2\nmap\n..\n")


# --------------------------------------------------------------------------
# DXF
# --------------------------------------------------------------------------


def write_dxf(path) -> None:
    import ezdxf

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4  # millimetres
    doc.layers.add("walls")
    doc.layers.add("racks")
    doc.layers.add("notes")
    msp = doc.modelspace()
    room = [(0, 0), (10000, 0), (10000, 6000), (0, 6000)]
    for a, b in zip(room, room[1:] + room[:1]):
        msp.add_line(a, b, dxfattribs={"layer": "walls"})
    msp.add_line((5000, 0), (5000, 4000), dxfattribs={"layer": "walls"})  # a partition touching the wall
    msp.add_lwpolyline(
        [(1000, 1000), (3000, 1000), (3000, 1500), (1000, 1500)], close=True, dxfattribs={"layer": "racks"}
    )
    msp.add_circle((7500, 3000), 400, dxfattribs={"layer": "racks"})
    hatch = msp.add_hatch(dxfattribs={"layer": "racks"})
    hatch.paths.add_polyline_path([(6500, 4500), (8500, 4500), (8500, 5000), (6500, 5000)], is_closed=True)
    msp.add_circle((2000, 4000), 300, dxfattribs={"layer": "notes"})
    msp.add_arc((2000, 6000), 800, 180, 360, dxfattribs={"layer": "walls"})  # a curved bay in the top wall
    doc.saveas(path)


def test_dxf_floor(tmp_path) -> None:
    path = tmp_path / "floor.dxf"
    write_dxf(path)
    params = ImportParams(
        clearance=200.0,
        layers=("walls", "racks"),
        wall_thickness=200.0,
        points=(("A", (2000.0, 3000.0)), ("B", (7500.0, 1000.0))),
    )
    res = import_map(path, params)
    scene = res.scene
    assert scene.meters_per_unit == 0.001
    circles = [ob for ob in scene.obstacles if isinstance(ob, CircleObstacle)]
    polys = [shapely.Polygon(ob.vertices) for ob in scene.obstacles if isinstance(ob, PolygonObstacle)]
    assert [(c.center, c.radius) for c in circles] == [((7500.0, 3000.0), 400.0)]  # the notes layer's is not read
    # The walls merge (they touch) and are cut into hole-free pieces; the room stays free.
    walls = shapely.union_all(
        [
            shapely.LineString([(0, 0), (10000, 0), (10000, 6000), (0, 6000), (0, 0)]),
            shapely.LineString([(5000, 0), (5000, 4000)]),
        ]
    ).buffer(100, cap_style="square", join_style="mitre")
    union = shapely.union_all(polys)
    assert union.covers(walls.buffer(-1e-6))
    # The arc's wall covers the true arc (sampled finely), thickness and all.
    t = np.linspace(math.pi, 2 * math.pi, 721)
    arc = shapely.LineString(np.c_[2000 + 800 * np.cos(t), 6000 + 800 * np.sin(t)])
    assert union.covers(arc.buffer(100 - 1e-3, cap_style="flat"))
    assert union.covers(shapely.box(1000, 1000, 3000, 1500)) and union.covers(shapely.box(6500, 4500, 8500, 5000))
    assert not union.intersects(shapely.box(200, 200, 4800, 900))
    # The drawing's extent: the walls' outer faces (the arc's square ends reach past the top wall).
    assert scene.bounds[:3] == pytest.approx((-100.0, -100.0, 10100.0)) and 6100 < scene.bounds[3] < 6120
    import arcpath

    plan = arcpath.plan(scene, ["A", "B"])
    assert plan.length > math.dist((2000, 3000), (7500, 1000))


# --------------------------------------------------------------------------
# The command: round trip and bad input
# --------------------------------------------------------------------------


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_round_trip(tmp_path, capsys) -> None:
    out = tmp_path / "w.toml"
    code, _stdout, err = run_cli(
        capsys,
        "scene",
        "import",
        str(WAREHOUSE),
        "--out",
        str(out),
        "--cell",
        "3",
        "--point",
        "A=4.5,184.5",
        "--point",
        "B=478.5,4.5",
        "--clearance",
        "1",
    )
    assert code == 0, err
    assert (
        "4444 blocked cells" in err and "202 obstacles" in err and "816 vertices" in err and "area added 0.00 %" in err
    )
    scene = load_scene(out)
    again = import_map(
        WAREHOUSE, ImportParams(cell=3.0, clearance=1.0, points=(("A", (4.5, 184.5)), ("B", (478.5, 4.5))))
    )
    assert scene == again.scene.with_changes(name=scene.name)
    assert scene.points == (("A", (4.5, 184.5)), ("B", (478.5, 4.5)))
    assert (scene.clearance, scene.min_turn_radius) == (1.0, 1.0)


def bad_inputs(tmp_path) -> dict[str, tuple[list[str], str]]:
    px = np.full((4, 4), 254)
    px[3, 0] = 0  # the bottom-left cell, [-1, -0.5] x [2, 2.5], is occupied
    good = write_map(tmp_path, px)
    cases: dict[str, tuple[list[str], str]] = {}
    (tmp_path / "noimage.yaml").write_text("resolution: 0.05\norigin: [0, 0, 0]\n")
    cases["yaml without image"] = ([str(tmp_path / "noimage.yaml")], "image: missing")
    (tmp_path / "nopgm.yaml").write_text("image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    cases["missing pgm"] = ([str(tmp_path / "nopgm.yaml")], "image file not found")
    (tmp_path / "short.pgm").write_bytes(b"P5\n4 4\n255\n" + bytes(10))
    (tmp_path / "short.yaml").write_text("image: short.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    cases["truncated pgm"] = ([str(tmp_path / "short.yaml")], "truncated PGM")
    for key, value in (("occupied_thresh", 1.5), ("free_thresh", -0.1)):
        (tmp_path / f"{key}.yaml").write_text(f"image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n{key}: {value}\n")
        cases[f"{key} out of range"] = ([str(tmp_path / f"{key}.yaml")], f"{key}: must be in [0, 1]")
    (tmp_path / "order.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.7\n")
    cases["free above occupied"] = ([str(tmp_path / "order.yaml")], "must be below occupied_thresh")
    (tmp_path / "floor.txt").write_text("hello\n")
    cases["unknown format"] = ([str(tmp_path / "floor.txt")], "unknown map format")
    write_dxf(tmp_path / "floor.dxf")
    cases["dxf without the layer"] = (
        [str(tmp_path / "floor.dxf"), "--layer", "doors", "--wall-thickness", "1"],
        "no layer 'doors'",
    )
    cases["dxf lines without thickness"] = ([str(tmp_path / "floor.dxf"), "--layer", "walls"], "give --wall-thickness")
    cases["point in an obstacle"] = ([good, "--point", "A=-0.9,2.1"], "route point 'A'")
    cases["point malformed"] = ([good, "--point", "A=1"], "expected NAME=X,Y")
    cases["cell for a ros map"] = ([good, "--cell", "2"], "--cell applies to MovingAI maps only")
    return cases


def test_cli_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys) -> None:
    cases = bad_inputs(tmp_path)
    for label, (argv, expect) in cases.items():
        out = tmp_path / "out" / f"{label}.toml"
        code, stdout, err = run_cli(capsys, "scene", "import", *argv, "--out", str(out))
        assert code == EXIT_INPUT, (label, err)
        assert stdout == "" and err.count("\n") == 1 and "Traceback" not in err, (label, err)
        assert expect in err, (label, err)
        assert not out.exists() and not (tmp_path / "out" / f"{label}.toml.part").exists(), label


def test_touching_rectangles_same_free_space_same_path() -> None:
    """The traced floor and the crude one of touching rectangles (the same free
    space) give the same shortest path on the TurtleBot3 world."""
    import arcpath
    from bench.map_import import row_rectangles  # the crude import the bench compares against

    res = import_map(TB3, ImportParams(clearance=0.1, points=(("A", (-1.8, -0.5)), ("B", (1.8, 0.5)))))
    crude = res.scene.with_changes(obstacles=row_rectangles(read_ros_map(TB3).grid()))
    assert len(crude.obstacles) > 500
    traced = arcpath.plan(res.scene, ["A", "B"])
    rows = arcpath.plan(crude, ["A", "B"])
    assert traced.length == pytest.approx(rows.length, rel=1e-9)


def test_png_image_reads_as_the_pgm(tmp_path) -> None:
    from PIL import Image

    rng = np.random.default_rng(11)
    px = rng.choice([0, 205, 254, 120], size=(12, 17))
    pgm = write_map(tmp_path, px)
    Image.fromarray(px.astype(np.uint8)).save(tmp_path / "m.png")
    (tmp_path / "png.yaml").write_text((tmp_path / "m.yaml").read_text().replace("m.pgm", "m.png"))
    a = read_ros_map(pgm)
    b = read_ros_map(tmp_path / "png.yaml")
    assert np.array_equal(a.values, b.values)
    assert set(np.unique(a.values).tolist()) == {-1, 0, 100}


def test_bench_synthetic_warehouse_small() -> None:
    """bench/map_import.py's synthetic warehouse (at 400 x 400 cells) imports as a ROS map, covered."""
    import sys
    import tempfile

    sys.path.insert(0, str(REPO / "bench"))
    from map_import import synthetic_blocked, write_ros_map

    blocked = synthetic_blocked(400)
    check_traced(Grid(blocked, (0.0, 0.0), 0.05))
    with tempfile.TemporaryDirectory() as d:
        res = import_map(write_ros_map(blocked, d))
    assert res.cells == int(blocked.sum()) and res.holes >= 0
    assert res.scene.bounds == pytest.approx((0.0, 0.0, 20.0, 20.0))
