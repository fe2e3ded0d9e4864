"""Named points a shift needs on a grid map nobody here made: pick faces, docks, stations.

A warehouse grid (a MovingAI map such as ``warehouse-10-20-10-2-1.map``) has
shelf blocks and the aisles between them, but no names. From the grid alone,
deterministically, on the **floor** (the largest 4-connected piece of free
cells: a point anywhere else could not be reached from it):

- **shelves** are the blocked components (8-connected) that do not touch the
  map's edge; the blocked components that do are **walls**;
- **pick faces** are free cells sharing a side with a shelf, thinned in order
  (shelf by shelf, in :func:`scipy.ndimage.label`'s row-major order, each
  shelf's cells row-major) so that no two kept are closer than
  ``face_spacing`` cells; a cell beside two shelves belongs to the first. They
  are named ``shelf{k}-{j}``: the ``j``-th face kept of shelf ``k``;
- **open areas** are the 4-connected components of free cells not touching a
  shelf, even at a corner (out of the aisles). **Docks** ``dock1``.. fill the
  largest, outermost first (by chessboard distance to a wall or the map's
  edge, then row-major), no two closer than ``dock_spacing`` cells, so a
  robot parked on one blocks no aisle and ``dock1``.. line the walls before
  the area's middle fills; **stations** ``station1``.. line the walls of the
  second-largest area (its cells nearest a wall, row-major), no two closer
  than ``station_spacing`` cells. With one open area there are no stations.

Points sit at cell centres. A cell centre is half a cell from a blocked
neighbour; each candidate is also checked against the scene's obstacles
(:func:`~arcpath.planner.scene_io.check_route_point`, the traced outlines may
cover a little more than the cells) and dropped when it is closer than the
clearance. Lengths in cells unless said; points in u.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy import ndimage

from arcpath.planner.errors import RouteError
from arcpath.planner.geometry import Point
from arcpath.planner.scene import PolygonObstacle, Scene, polygon_shapes
from arcpath.planner.scene_io import check_route_point

from .trace import Grid

__all__ = ["GridPointParams", "GridPoints", "name_grid_points", "with_grid_points"]


@dataclass(frozen=True, slots=True)
class GridPointParams:
    """How densely to name a grid's points (spacings in cells, centre to centre).

    Attributes
    ----------
    face_spacing : least distance between two pick faces
    dock_spacing : least distance between two docks (make ``dock_spacing * cell``
        exceed the fleet's separation, so parked robots leave room between them)
    station_spacing : least distance between two stations
    docks, stations : at most this many (the first in order), or None for all that fit
    """

    face_spacing: float = 2.0
    dock_spacing: float = 3.0
    station_spacing: float = 3.0
    docks: int | None = None
    stations: int | None = None

    def __post_init__(self) -> None:
        for name in ("face_spacing", "dock_spacing", "station_spacing"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 1.0):
                raise ValueError(f"{name} must be a finite number of cells >= 1, got {value!r}")
        for name in ("docks", "stations"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")


@dataclass(frozen=True, slots=True)
class GridPoints:
    """What :func:`name_grid_points` named (points in u, in naming order).

    Attributes
    ----------
    faces, docks, stations : (name, (x, y)) pairs
    shelves : how many shelf blocks the grid has
    dropped : candidates (after thinning) refused for the scene's clearance
    """

    faces: tuple[tuple[str, Point], ...]
    docks: tuple[tuple[str, Point], ...]
    stations: tuple[tuple[str, Point], ...]
    shelves: int
    dropped: int

    @property
    def points(self) -> tuple[tuple[str, Point], ...]:
        """Faces, then stations, then docks."""
        return self.faces + self.stations + self.docks

    def summary(self) -> str:
        return (
            f"{len(self.faces)} pick faces on {self.shelves} shelves, {len(self.stations)} stations, "
            f"{len(self.docks)} docks ({self.dropped} candidates too close to an obstacle)"
        )


_CROSS = ndimage.generate_binary_structure(2, 1)
_SQUARE = ndimage.generate_binary_structure(2, 2)


def _thin(cells: list[tuple[int, int]], spacing: float, limit: int | None) -> list[tuple[int, int]]:
    """Greedy in order: keep a cell unless one kept is closer than ``spacing`` (cells)."""
    kept: list[tuple[int, int]] = []
    buckets: dict[tuple[int, int], list[tuple[int, int]]] = {}
    reach = math.ceil(spacing)
    s2 = spacing * spacing - 1e-9
    for r, c in cells:
        if limit is not None and len(kept) >= limit:
            break
        br, bc = r // reach, c // reach
        near = (q for dr in (-1, 0, 1) for dc in (-1, 0, 1) for q in buckets.get((br + dr, bc + dc), ()))
        if any((q[0] - r) ** 2 + (q[1] - c) ** 2 < s2 for q in near):
            continue
        kept.append((r, c))
        buckets.setdefault((br, bc), []).append((r, c))
    return kept


def name_grid_points(grid: Grid, scene: Scene | None = None, params: GridPointParams = GridPointParams()) -> GridPoints:
    """Pick faces, docks and stations of ``grid`` (see the module), checked against
    ``scene``'s obstacles and clearance when given (the scene imported from the grid).

    >>> from arcpath.interop.movingai import parse_movingai
    >>> g = parse_movingai("type octile\\nheight 5\\nwidth 9\\nmap\\n" + "\\n".join(
    ...     ["@@@@@@@@@", "@.......@", "@.....@.@", "@.......@", "@@@@@@@@@"]) + "\\n")
    >>> got = name_grid_points(g)
    >>> [n for n, _ in got.faces], got.faces[0][1], [n for n, _ in got.docks]
    (['shelf1-1', 'shelf1-2'], (6.5, 3.5), ['dock1', 'dock2'])
    """
    blocked = grid.blocked
    rows = blocked.shape[0]
    labels, count = ndimage.label(blocked, structure=_SQUARE)
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    is_wall = np.isin(labels, edge[edge > 0])
    shelf_ids = [k for k in range(1, count + 1) if k not in set(edge.tolist())]
    shelf = blocked & ~is_wall
    pieces, n_pieces = ndimage.label(~blocked, structure=_CROSS)
    if n_pieces:  # the floor: the largest piece of free cells (a point elsewhere could not be reached)
        biggest = 1 + int(np.argmax(ndimage.sum_labels(~blocked, pieces, index=np.arange(1, n_pieces + 1))))
        free = pieces == biggest
    else:
        free = np.zeros_like(blocked)

    def centre(r: int, c: int) -> Point:
        x0, y0 = grid.origin
        return (x0 + (c + 0.5) * grid.cell, y0 + (rows - 1 - r + 0.5) * grid.cell)

    dropped = 0

    polys = [ob for ob in scene.obstacles if isinstance(ob, PolygonObstacle)] if scene is not None else []
    tree = shapely.STRtree(polygon_shapes([ob.vertices for ob in polys])) if polys else None
    any_circle = scene is not None and len(polys) < len(scene.obstacles)

    def usable(cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
        """The cells whose centres :func:`check_route_point` accepts (only the centres an obstacle
        comes near, or every one when the scene has discs, are checked one by one)."""
        nonlocal dropped
        if scene is None or not cells:
            return cells
        pts = [centre(r, c) for r, c in cells]
        near = np.ones(len(cells), dtype=bool) if any_circle else np.zeros(len(cells), dtype=bool)
        if tree is not None:
            hits = tree.query(shapely.points(pts), predicate="dwithin", distance=scene.clearance + 1e-6)
            near[hits[0]] = True
        x0, y0, x1, y1 = scene.bounds
        out = []
        for q, p, check in zip(cells, pts, near.tolist()):
            try:
                if check or not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
                    check_route_point(scene, "candidate", p)
            except RouteError:
                dropped += 1
                continue
            out.append(q)
        return out

    # pick faces, shelf by shelf
    owner = np.zeros_like(labels)
    for k in reversed(shelf_ids):  # the first shelf wins a cell beside two
        owner[ndimage.binary_dilation(labels == k, structure=_CROSS) & free] = k
    face_cells = [(int(r), int(c)) for k in shelf_ids for r, c in zip(*np.nonzero(owner == k))]
    kept_faces = _thin(usable(face_cells), params.face_spacing, None)
    per_shelf: dict[int, int] = {}
    faces = []
    index = {k: i + 1 for i, k in enumerate(shelf_ids)}
    for r, c in kept_faces:
        k = index[int(owner[r, c])]
        per_shelf[k] = per_shelf.get(k, 0) + 1
        faces.append((f"shelf{k}-{per_shelf[k]}", centre(r, c)))

    # open areas, the largest first (ties: the one whose first cell comes first)
    near_shelf = ndimage.binary_dilation(shelf, structure=_SQUARE) if shelf.any() else np.zeros_like(shelf)
    open_cells = free & ~near_shelf
    areas, n_areas = ndimage.label(open_cells, structure=_CROSS)
    sizes = ndimage.sum_labels(open_cells, areas, index=np.arange(1, n_areas + 1)) if n_areas else np.array([])
    firsts = {}
    for k in range(1, n_areas + 1):
        rr, cc = np.nonzero(areas == k)
        firsts[k] = (int(rr[0]), int(cc[0]))
    order = sorted(range(1, n_areas + 1), key=lambda k: (-int(sizes[k - 1]), firsts[k]))
    padded = np.pad(~is_wall, 1, constant_values=False)
    depth = ndimage.distance_transform_cdt(padded, metric="chessboard")[1:-1, 1:-1]

    def area_cells(k: int) -> list[tuple[int, int]]:
        rr, cc = np.nonzero(areas == k)
        return sorted(((int(r), int(c)) for r, c in zip(rr, cc)), key=lambda q: (int(depth[q]), q))

    docks: list[tuple[str, Point]] = []
    stations: list[tuple[str, Point]] = []
    if order:
        kept = _thin(usable(area_cells(order[0])), params.dock_spacing, params.docks)
        docks = [(f"dock{i + 1}", centre(r, c)) for i, (r, c) in enumerate(kept)]
    if len(order) > 1:
        cells = area_cells(order[1])
        outer = int(depth[cells[0]])
        rim = [q for q in cells if int(depth[q]) == outer]
        kept = _thin(usable(rim), params.station_spacing, params.stations)
        stations = [(f"station{i + 1}", centre(r, c)) for i, (r, c) in enumerate(kept)]
    return GridPoints(tuple(faces), tuple(docks), tuple(stations), len(shelf_ids), dropped)


def with_grid_points(scene: Scene, grid: Grid, params: GridPointParams = GridPointParams()) -> tuple[Scene, GridPoints]:
    """``scene`` (imported from ``grid``) with the named points of :func:`name_grid_points` added after
    its own; ``ValueError`` when a name is already taken."""
    named = name_grid_points(grid, scene, params)
    taken = {n for n, _ in scene.points}
    clash = [n for n, _ in named.points if n in taken]
    if clash:
        raise ValueError(f"point {clash[0]!r} is already named in the scene")
    return scene.with_changes(points=scene.points + named.points), named
