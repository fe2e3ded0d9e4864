"""Occupancy grids to obstacles: conservative, traced region by region.

Every blocked cell ends up inside the obstacles, and the obstacles add little
else:

1. **Pinches.** Two blocked cells that meet only at a corner would make
   obstacles that touch at a point; the free cell of each such 2 x 2
   checkerboard is filled (one cell of area added), until none is left.
2. **Regions.** Blocked cells that share an edge form one region; its
   boundary is traced exactly (a rectilinear polygon, corners only), with
   one outer ring and a ring per hole.
3. **Holes.** The scene format has no holes, so a region with holes is cut
   into hole-free pieces by straight cuts along half-integer grid lines
   through every hole (the fewest cuts that stab all holes, vertical or
   horizontal, whichever crosses the region less). The pieces touch along
   the cuts; the free space inside stays free.
4. **Simplification, outward only.** A staircase of corners is replaced by a
   chord when every skipped corner lies inside it (so the chord only adds
   area) within ``max_deviation`` cells of it, the edges on cuts stay, and
   the area added to a piece stays within ``max_area_added`` of its own.
   A simplified piece that would touch another region, overlap another
   piece or stop being a simple polygon is kept as traced.

Coordinates: the grid's row 0 is the top of the map (the largest y), and
``origin`` is the lower-left corner of the lower-left cell, in scene units
(u); a cell is ``cell`` u square.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy import ndimage
from shapely import STRtree

from arcpath.planner.geometry import Point
from arcpath.planner.merge import split_holes
from arcpath.planner.params import check_range
from arcpath.planner.scene_io import MAX_POLYGON_VERTICES

__all__ = ["Grid", "TraceParams", "Traced", "fill_pinches", "split_holes", "trace_grid", "trace_rings"]

#: Most corners a chord may skip (bounds the work per kept corner).
_SPAN = 128


@dataclass(frozen=True, slots=True)
class Grid:
    """A map's cells: ``blocked[r, c]`` is True where the robot may not be.

    Attributes
    ----------
    blocked : bool array (rows, columns); row 0 is the top of the map
    origin : (x, y), u: lower-left corner of the lower-left cell
    cell : u, the side of a cell
    """

    blocked: np.ndarray
    origin: Point = (0.0, 0.0)
    cell: float = 1.0

    def __post_init__(self) -> None:
        b = np.asarray(self.blocked, dtype=bool)
        if b.ndim != 2 or b.shape[0] < 1 or b.shape[1] < 1:
            raise ValueError(f"blocked must be a non-empty 2-D array, got shape {b.shape}")
        object.__setattr__(self, "blocked", b)
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        check_range("Grid", "cell", self.cell, 0.0, lo_open=True)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """The map's extent (u): xmin, ymin, xmax, ymax."""
        rows, cols = self.blocked.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + cols * self.cell, y0 + rows * self.cell)


@dataclass(frozen=True, slots=True)
class TraceParams:
    """How far the tracing may go outward.

    Attributes
    ----------
    max_deviation : cells, > 0
        Farthest a skipped corner may lie inside a chord.
    max_area_added : fraction >= 0
        Area a piece may gain by simplification, as a share of its cells' area.
    max_vertices : how many corners one obstacle may have; bigger pieces are cut in two.
    """

    max_deviation: float = 1.0
    max_area_added: float = 0.02
    max_vertices: int = MAX_POLYGON_VERTICES

    def __post_init__(self) -> None:
        check_range("TraceParams", "max_deviation", self.max_deviation, 0.0, lo_open=True)
        check_range("TraceParams", "max_area_added", self.max_area_added, 0.0, lo_open=False)
        if not (isinstance(self.max_vertices, int) and self.max_vertices >= 8):
            raise ValueError(f"TraceParams.max_vertices must be an int >= 8, got {self.max_vertices!r}")


@dataclass(frozen=True, slots=True)
class Traced:
    """What :func:`trace_grid` made.

    Attributes
    ----------
    outlines : counter-clockwise outlines (u), one per obstacle, first vertex not repeated
    cells : blocked cells in the map
    filled : free cells filled to remove pinches
    regions : edge-connected regions of blocked cells (after filling)
    holes : free holes inside them (kept free)
    cell_area : u^2, the blocked cells' area
    area_added : u^2, the obstacles' area beyond the blocked cells'
    """

    outlines: tuple[tuple[Point, ...], ...]
    cells: int
    filled: int
    regions: int
    holes: int
    cell_area: float
    area_added: float

    @property
    def vertices(self) -> int:
        return sum(len(v) for v in self.outlines)

    @property
    def area_added_fraction(self) -> float:
        """Area added as a share of the blocked cells' (0 without blocked cells)."""
        return self.area_added / self.cell_area if self.cell_area > 0 else 0.0


def fill_pinches(blocked: np.ndarray) -> np.ndarray:
    """A copy of ``blocked`` with a free cell of every diagonal pinch filled,
    repeated until no two blocked cells meet at a corner only."""
    b = np.array(blocked, dtype=bool, copy=True)
    while True:
        tl, tr, bl, br = b[:-1, :-1], b[:-1, 1:], b[1:, :-1], b[1:, 1:]
        p1 = tl & br & ~tr & ~bl
        p2 = tr & bl & ~tl & ~br
        if not (p1.any() or p2.any()):
            return b
        r, c = np.nonzero(p1)
        b[r, c + 1] = True
        r, c = np.nonzero(p2)
        b[r, c] = True


def trace_rings(up: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The boundary rings of a pinch-free grid and the blocked cell left of each.

    ``up[j, i]`` is the cell [i, i+1] x [j, j+1] (row 0 at the bottom). Each
    ring is an (n, 2) integer array of its corners, walked with the blocked
    cells on the left: outer rings counter-clockwise, holes clockwise. The
    second array gives, per ring, the (j, i) of a blocked cell on its left.
    """
    rows, cols = up.shape
    p = np.zeros((rows + 2, cols + 2), dtype=np.int8)
    p[1:-1, 1:-1] = up
    # Horizontal edges at y = j (padded), between cells (j-1, i) and (j, i):
    # +1 when the cell below is blocked (edge runs west), -1 when above (east).
    h = p[:-1, :] - p[1:, :]  # shape (rows+1, cols+2); row k is y = k+1 in padded coords
    v = p[:, :-1] - p[:, 1:]  # shape (rows+2, cols+1); column k is x = k+1: +1 left blocked (north)
    starts: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    cellj: list[np.ndarray] = []
    celli: list[np.ndarray] = []
    stride = cols + 3
    for sign in (1, -1):
        # Horizontal runs: maximal stretches of one sign along a row.
        m = h == sign
        pad = np.zeros((m.shape[0], 1), dtype=bool)
        d = np.diff(np.hstack([pad, m, pad]).astype(np.int8), axis=1)
        rr, c0 = np.nonzero(d == 1)
        _, c1 = np.nonzero(d == -1)
        y = rr + 1
        if sign == 1:  # blocked below: runs west, from x = c1 to x = c0
            starts.append(y * stride + c1)
            ends.append(y * stride + c0)
            cellj.append(y - 1)
        else:  # blocked above: runs east
            starts.append(y * stride + c0)
            ends.append(y * stride + c1)
            cellj.append(y)
        celli.append(c0)
        m = v == sign
        pad = np.zeros((1, m.shape[1]), dtype=bool)
        d = np.diff(np.vstack([pad, m, pad]).astype(np.int8), axis=0)
        cc, r0 = np.nonzero(d.T == 1)  # transposed so runs come column by column
        _, r1 = np.nonzero(d.T == -1)
        x = cc + 1
        if sign == 1:  # blocked left: runs north, from y = r0 to y = r1
            starts.append(r0 * stride + x)
            ends.append(r1 * stride + x)
            celli.append(x - 1)
        else:  # blocked right: runs south
            starts.append(r1 * stride + x)
            ends.append(r0 * stride + x)
            celli.append(x)
        cellj.append(r0)
    s = np.concatenate(starts)
    e = np.concatenate(ends)
    cj = np.concatenate(cellj) - 1
    ci = np.concatenate(celli) - 1
    if s.size == 0:
        return [], np.zeros((0, 2), dtype=np.int64)
    order = np.argsort(s, kind="stable")
    s_sorted = s[order]
    nxt = order[np.searchsorted(s_sorted, e)]
    if not np.array_equal(s[nxt], e):  # a pinch left: the grid was not filled
        raise ValueError("grid has diagonal pinches; fill them first (fill_pinches)")
    seen = np.zeros(s.size, dtype=bool)
    nxt_list = nxt.tolist()
    rings: list[np.ndarray] = []
    lefts: list[tuple[int, int]] = []
    for k0 in range(s.size):
        if seen[k0]:
            continue
        ring = [k0]
        k = nxt_list[k0]
        while k != k0:
            ring.append(k)
            k = nxt_list[k]
        idx = np.asarray(ring)
        seen[idx] = True
        ids = s[idx]
        rings.append(np.stack([ids % stride - 1, ids // stride - 1], axis=1))
        lefts.append((int(cj[k0]), int(ci[k0])))
    return rings, np.asarray(lefts, dtype=np.int64).reshape(-1, 2)


def _ring_area(ring: np.ndarray) -> float:
    """Shoelace area of a ring (not closed); positive counter-clockwise."""
    x = ring[:, 0].astype(float)
    y = ring[:, 1].astype(float)
    return 0.5 * float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1]) + x[-1] * y[0] - x[0] * y[-1])


def _next(a: np.ndarray) -> np.ndarray:
    """``a`` shifted so row k holds row k + 1 (cyclically): ``np.roll(a, -1, 0)``, cheaper on small arrays."""
    return np.concatenate([a[1:], a[:1]])


def _ccw(coords: np.ndarray) -> np.ndarray:
    """Corners of a ring (not closed), counter-clockwise, collinear ones dropped."""
    c = np.asarray(coords, dtype=float)
    if _ring_area(c) < 0:
        c = c[::-1]
    while len(c) > 3:
        prev = np.concatenate([c[-1:], c[:-1]])
        nxt = _next(c)
        cross = (c[:, 0] - prev[:, 0]) * (nxt[:, 1] - c[:, 1]) - (c[:, 1] - prev[:, 1]) * (nxt[:, 0] - c[:, 0])
        keep = cross != 0
        if keep.all():
            break
        c = c[keep]
    return c


def _simplify_ring(ring: np.ndarray, params: TraceParams) -> np.ndarray:
    """Outward chords over a counter-clockwise ring's staircases (see the module)."""
    n = len(ring)
    if n <= 4:
        return ring
    x, y = ring[:, 0], ring[:, 1]
    # An edge on a cut (a half-integer line) must stay: chords may not skip it.
    nx, ny = _next(x), _next(y)
    on_cut = ((x == nx) & (x != np.floor(x))) | ((y == ny) & (y != np.floor(y)))
    fixed = np.flatnonzero(on_cut)
    start = int(fixed[0]) if fixed.size else int(np.lexsort((y, x))[0])
    order = (np.arange(n + 1) + start) % n
    v = ring[order]  # closed: v[n] == v[0]
    fixed_edge = on_cut[order[:-1]]
    # A corner on a cut starts or ends no chord, so no chord closes a hole's half.
    cut_corner = (v[:, 0] != np.floor(v[:, 0])) | (v[:, 1] != np.floor(v[:, 1]))
    area = abs(_ring_area(ring))
    budget = params.max_area_added * area
    if budget < 0.5:  # the least a chord adds between whole-cell corners is half a cell
        return ring
    dev = params.max_deviation
    vx, vy = v[:, 0], v[:, 1]
    xs, ys = vx.tolist(), vy.tolist()
    pref = np.concatenate([[0.0], np.cumsum(vx[:-1] * vy[1:] - vx[1:] * vy[:-1])])
    fixed_pref = np.concatenate([[0], np.cumsum(fixed_edge)])
    cut_l, fp = cut_corner.tolist(), fixed_pref.tolist()
    out = [0]
    used = 0.0
    i = 0
    while i < n:
        # The shortest chord, i -> i+2, first, in plain floats: most corners fail it.
        if i + 2 > n or cut_l[i] or cut_l[i + 2] or fp[i + 2] != fp[i]:
            out.append(i + 1)
            i += 1
            continue
        c1 = (xs[i + 2] - xs[i]) * (ys[i + 1] - ys[i]) - (ys[i + 2] - ys[i]) * (xs[i + 1] - xs[i])
        if c1 < 0:
            out.append(i + 1)
            i += 1
            continue
        width = 8
        while True:
            jmax = min(n, i + width)
            js = np.arange(i + 2, jmax + 1)
            ks = np.arange(i + 1, jmax)
            dx = (vx[js] - vx[i])[:, None]
            dy = (vy[js] - vy[i])[:, None]
            cross = dx * (vy[ks] - vy[i])[None, :] - dy * (vx[ks] - vx[i])[None, :]
            length = np.hypot(dx, dy)
            mask = ks[None, :] < js[:, None]
            inside = np.where(mask, cross >= 0, True).all(axis=1)
            near = np.where(mask, cross <= dev * length, True).all(axis=1)
            added = -0.5 * (pref[js] - pref[i] + vx[js] * vy[i] - vx[i] * vy[js])
            ok = (
                inside
                & near
                & (fixed_pref[js] == fixed_pref[i])
                & (used + added <= budget)
                & (length[:, 0] > 0)
                & ~cut_corner[js]
            )
            bad = np.flatnonzero(~ok)
            take = int(bad[0]) if bad.size else len(js)
            if take < len(js) or jmax >= min(n, i + _SPAN):
                break
            width *= 2  # every chord in the window holds: look further
        if take == 0:
            out.append(i + 1)
            i += 1
        else:
            j = int(js[take - 1])
            used += float(added[take - 1])
            out.append(j)
            i = j
    keep = out[:-1] if out[-1] == n else out
    return _ccw(v[keep])


def trace_grid(grid: Grid, params: TraceParams = TraceParams()) -> Traced:
    """Conservative traced obstacles of ``grid`` (see the module).

    >>> g = Grid(np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]], dtype=bool))
    >>> t = trace_grid(g)
    >>> t.cells, t.regions, t.holes, len(t.outlines), t.area_added
    (8, 1, 1, 2, 0.0)
    """
    blocked = grid.blocked
    cells = int(np.count_nonzero(blocked))
    up = fill_pinches(blocked[::-1])
    filled = int(np.count_nonzero(up)) - cells
    labels, _ = ndimage.label(up)
    rings, lefts = trace_rings(up)
    outer: dict[int, np.ndarray] = {}
    holes: dict[int, list[np.ndarray]] = {}
    for ring, (j, i) in zip(rings, lefts):
        lab = int(labels[j, i])
        if _ring_area(ring) > 0:
            outer[lab] = ring
        else:
            holes.setdefault(lab, []).append(ring)
    nholes = sum(len(h) for h in holes.values())
    # Hole-free pieces (corner coordinates in cells), each with its region.
    pieces: list[np.ndarray] = []
    region_of: list[int] = []
    for lab, ring in outer.items():
        if lab not in holes and len(ring) <= params.max_vertices:
            pieces.append(ring.astype(float))  # traced: counter-clockwise, corners only
            region_of.append(lab)
            continue
        poly = shapely.Polygon(ring, [h for h in holes.get(lab, [])])
        for part in split_holes(poly, params.max_vertices, on_grid=True):
            pieces.append(_ccw(np.asarray(part.exterior.coords[:-1])))
            region_of.append(lab)
    simple = [_simplify_ring(p, params) for p in pieces]
    # Keep a simplified piece only when it is simple, covers its piece, and
    # touches no other region's piece nor overlaps a piece of its own region.
    orig_shapes = shapely.polygons([shapely.linearrings(p) for p in pieces]) if pieces else np.empty(0)
    simp_shapes = shapely.polygons([shapely.linearrings(p) for p in simple]) if pieces else np.empty(0)
    changed = np.array([len(a) != len(b) for a, b in zip(pieces, simple)], dtype=bool)
    if changed.any():
        idx = np.flatnonzero(changed)
        good = shapely.is_valid(simp_shapes[idx]) & shapely.covers(simp_shapes[idx], orig_shapes[idx])
        revert = set(idx[~good].tolist())
        region_arr = np.asarray(region_of)
        for shapes in (simp_shapes, orig_shapes):
            tree = STRtree(shapes)
            a, b = tree.query(simp_shapes[idx], predicate="intersects")
            a = idx[a]
            for p, q in zip(a.tolist(), b.tolist()):
                if p == q:
                    continue
                if region_arr[p] != region_arr[q]:
                    revert.update((p, q))
                elif shapely.area(shapely.intersection(simp_shapes[p], shapes[q])) > 0:
                    revert.update((p, q))
        for k in revert:
            simple[k] = pieces[k]
    x0, y0 = grid.origin
    cs = grid.cell
    outlines = tuple(tuple((x0 + float(px) * cs, y0 + float(py) * cs) for px, py in p) for p in simple)
    area_cells = sum(abs(_ring_area(p)) for p in simple)
    return Traced(
        outlines=outlines,
        cells=cells,
        filled=filled,
        regions=len(outer),
        holes=nholes,
        cell_area=cells * cs * cs,
        area_added=(area_cells - cells) * cs * cs,
    )
