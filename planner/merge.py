"""Touching and overlapping polygon obstacles, merged into their union.

The planner works on the free space, and two polygons that touch or overlap
leave the same free space as their union. Planned separately they cost more
than they should: the corners each has inside the other, or on their shared
edge, get corner circles and tangents although they are no corners of the
free space, and on a floor of many touching pieces (a map imported cell run
by cell run, a CAD drawing's walls) that makes planning several times slower.
:func:`merge_obstacles` replaces every group of polygons that touch or
overlap (even at a single point) by their union, computed by shapely: exact
for touching pieces (the union's corners are the pieces' own), and to
round-off where edges cross. A union with holes (a ring of walls round a room)
is cut into hole-free pieces along straight lines through the holes
(:func:`split_holes`), since an obstacle is a simple polygon; the pieces touch
along the cuts, and a cut's ends lie on the union's boundary, never inside it.
Collinear corners are dropped. Circles are never polygonised: a circle stays
as it is, whatever it touches.

The scene keeps its obstacles as written (names, the file round trip); the
planner merges when it builds its graph (:func:`planner.graph.build_graph`).

Lengths in scene units (u).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import shapely

from .scene import Obstacle, PolygonObstacle, Scene, polygon_shapes
from .scene_io import MAX_POLYGON_VERTICES

__all__ = ["components", "merge_obstacles", "merged_scene", "polygon_parts", "split_holes"]


def _crossings(edges_lo: np.ndarray, edges_hi: np.ndarray, cut: float) -> int:
    return int(np.count_nonzero((edges_lo < cut) & (edges_hi > cut)))


def _choose_cuts(holes: list[np.ndarray], axis: int, rings: list[np.ndarray], on_grid: bool) -> tuple[list[float], int]:
    """Cut positions along ``axis`` (0: lines x = c) that stab every hole,
    and how many ring edges they cross in all.

    Holes are grouped greedily (the fewest lines that stab all their spans);
    within a group's common span the line crossing fewest edges is taken:
    among half-integers on a grid (``on_grid``), else among a few evenly
    spaced positions strictly inside the span."""
    los, his = [], []
    for ring in rings:
        a = ring[:, axis]
        b = np.roll(ring[:, axis], -1)
        los.append(np.minimum(a, b))
        his.append(np.maximum(a, b))
    lo_all = np.concatenate(los).astype(float)
    hi_all = np.concatenate(his).astype(float)
    spans = sorted(((float(h[:, axis].min()), float(h[:, axis].max())) for h in holes), key=lambda s: s[1])
    cuts: list[float] = []
    total = 0

    def close(lo: float, hi: float) -> None:
        nonlocal total
        if on_grid:
            cands = np.arange(math.floor(lo), math.ceil(hi)) + 0.5
            cands = cands[(cands > lo) & (cands < hi)]
            if cands.size > 64:
                cands = cands[np.linspace(0, cands.size - 1, 64).astype(int)]
        else:
            cands = lo + (hi - lo) * (np.arange(1, 16) / 16.0)
        counts = [_crossings(lo_all, hi_all, c) for c in cands]
        best = int(np.argmin(counts))
        cuts.append(float(cands[best]))
        total += counts[best]

    group: tuple[float, float] | None = None
    for lo, hi in spans:
        if group is None or lo >= group[1]:
            if group is not None:
                close(*group)
            group = (lo, hi)
        else:
            group = (max(group[0], lo), group[1])
    if group is not None:
        close(*group)
    return sorted(cuts), total


def polygon_parts(geom) -> list[shapely.Polygon]:
    if isinstance(geom, shapely.Polygon):
        return [geom] if not geom.is_empty and geom.area > 0 else []
    if hasattr(geom, "geoms"):
        out: list[shapely.Polygon] = []
        for g in geom.geoms:
            out += polygon_parts(g)
        return out
    return []


def _strip_split(poly: shapely.Polygon, cuts: list[float], axis: int) -> list[shapely.Polygon]:
    minx, miny, maxx, maxy = poly.bounds
    edges = [minx - 1.0 if axis == 0 else miny - 1.0, *cuts, maxx + 1.0 if axis == 0 else maxy + 1.0]
    out: list[shapely.Polygon] = []
    for a, b in itertools.pairwise(edges):
        box = shapely.box(a, miny - 1, b, maxy + 1) if axis == 0 else shapely.box(minx - 1, a, maxx + 1, b)
        out += polygon_parts(shapely.intersection(poly, box))
    return out


def split_holes(
    poly: shapely.Polygon, max_vertices: int = MAX_POLYGON_VERTICES, *, on_grid: bool = False, depth: int = 0
) -> list[shapely.Polygon]:
    """Hole-free pieces of ``poly`` whose union is ``poly``, each with at most
    ``max_vertices`` corners, cut along straight lines through the holes.

    ``on_grid``: the corners are whole numbers, and the cuts go along
    half-integer lines (so the pieces' corners stay on a half-cell grid).

    >>> ring = shapely.box(0, 0, 3, 3).difference(shapely.box(1, 1, 2, 2))
    >>> parts = split_holes(ring)
    >>> len(parts), [len(p.interiors) for p in parts], sum(p.area for p in parts)
    (2, [0, 0], 8.0)
    """
    holes = [np.asarray(r.coords[:-1]) for r in poly.interiors]
    nverts = len(poly.exterior.coords) - 1 + sum(len(h) for h in holes)
    if not holes and nverts <= max_vertices:
        return [poly]
    if depth > 40:
        raise ValueError("cannot split a region into hole-free pieces")
    if holes:
        rings = [np.asarray(poly.exterior.coords[:-1])] + holes
        vcuts, vcost = _choose_cuts(holes, 0, rings, on_grid)
        hcuts, hcost = _choose_cuts(holes, 1, rings, on_grid)
        cuts, axis = (vcuts, 0) if vcost <= hcost else (hcuts, 1)
    else:  # too many corners: halve across the longer side
        minx, miny, maxx, maxy = poly.bounds
        axis = 0 if maxx - minx >= maxy - miny else 1
        lo, hi = (minx, maxx) if axis == 0 else (miny, maxy)
        mid = (lo + hi) / 2
        cuts = [math.floor(mid) + 0.5 if on_grid else mid]
    out: list[shapely.Polygon] = []
    for piece in _strip_split(poly, cuts, axis):
        out += split_holes(shapely.simplify(piece, 0.0), max_vertices, on_grid=on_grid, depth=depth + 1)
    return out


def components(n: int, a: np.ndarray, b: np.ndarray) -> list[int]:
    """Connected components of the undirected graph on ``0..n-1`` with edges ``a[k]--b[k]``:
    each node's label, the least node of its component (union-find with path halving; no
    SciPy, which a plan's process does not import)."""
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in zip(a.tolist(), b.tolist()):
        ri, rj = root(i), root(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    return [root(i) for i in range(n)]


def merge_obstacles(obstacles: Sequence[Obstacle], max_vertices: int = MAX_POLYGON_VERTICES) -> tuple[Obstacle, ...]:
    """``obstacles`` with every group of polygons that touch or overlap replaced
    by their union, cut into hole-free pieces of at most ``max_vertices`` corners.

    A polygon that meets no other is kept as it is (the same object), and so
    is every circle; the result is in the order of each group's first member.
    A merged piece is named after the group's first member, with how many
    were merged (and which piece, when the union was cut).

    >>> a = PolygonObstacle("a", ((0, 0), (2, 0), (2, 1), (0, 1)))
    >>> b = PolygonObstacle("b", ((2, 0), (3, 0), (3, 1), (2, 1)))
    >>> [(ob.name, ob.vertices) for ob in merge_obstacles([a, b])]
    [('a and 1 more', ((3.0, 0.0), (3.0, 1.0), (0.0, 1.0), (0.0, 0.0)))]
    """
    obstacles = tuple(obstacles)
    polys = [k for k, ob in enumerate(obstacles) if isinstance(ob, PolygonObstacle)]
    if len(polys) < 2:
        return obstacles
    geoms = polygon_shapes([obstacles[k].vertices for k in polys])  # type: ignore[union-attr]
    a, b = shapely.STRtree(geoms).query(geoms, predicate="intersects")
    n = len(polys)
    label = components(n, a, b)
    members: dict[int, list[int]] = {}
    for i, lab in enumerate(label):
        members.setdefault(int(lab), []).append(i)
    if len(members) == n:
        return obstacles
    group_of = {polys[g[0]]: g for g in members.values()}
    out: list[Obstacle] = []
    for k, ob in enumerate(obstacles):
        if not isinstance(ob, PolygonObstacle):
            out.append(ob)
            continue
        group = group_of.get(k)
        if group is None:
            continue  # merged into an earlier member's group
        if len(group) == 1:
            out.append(ob)
            continue
        union = shapely.union_all(geoms[group])
        pieces = [p for part in polygon_parts(union) for p in split_holes(shapely.simplify(part, 0.0), max_vertices)]
        name = f"{ob.name} and {len(group) - 1} more"
        for j, piece in enumerate(pieces):
            label_j = name if len(pieces) == 1 else f"{name} (piece {j + 1} of {len(pieces)})"
            out.append(PolygonObstacle(label_j, tuple(piece.exterior.coords)[:-1]))
    return tuple(out)


def merged_scene(scene: Scene, max_vertices: int = MAX_POLYGON_VERTICES) -> Scene:
    """``scene`` with its obstacles merged (:func:`merge_obstacles`); ``scene``
    itself when no two polygons touch or overlap."""
    merged = merge_obstacles(scene.obstacles, max_vertices)
    if len(merged) == len(scene.obstacles) and all(x is y for x, y in zip(merged, scene.obstacles)):
        return scene
    return scene.with_changes(obstacles=merged)
