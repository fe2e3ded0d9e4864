"""CAD floor plans (DXF, read with ezdxf) as obstacles.

On the layers asked for (all layers when none are named):

- a closed ``LWPOLYLINE`` or ``POLYLINE`` is a polygon obstacle;
- a ``CIRCLE`` is a circle obstacle (exact);
- a ``HATCH`` is the area inside its outer boundary paths (its islands are
  filled: conservative);
- a ``LINE``, an ``ARC`` and an open polyline (or open ``ELLIPSE`` or
  ``SPLINE``) is a wall ``wall_thickness`` wide centred on it, with square
  ends (half the thickness past each end) so walls meeting at a corner
  close it; a closed ``ELLIPSE`` or ``SPLINE`` is a polygon obstacle.

Curves (arcs, bulges in polylines, hatch edges, ellipses, splines) are
flattened to chords within a small tolerance and the result grown by that
tolerance plus ezdxf's Bezier error bound, so the obstacle covers the true
curve. Obstacles that touch or overlap are merged into one, and a
merged area with holes (a room's walls) is cut into hole-free pieces
(:func:`~arcpath.planner.merge.split_holes`). ``$INSUNITS`` gives the
scene's ``meters_per_unit`` (1 when unitless).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import shapely

from arcpath.planner.geometry import Point
from arcpath.planner.merge import split_holes
from arcpath.planner.scene import CircleObstacle

from .errors import MapError

__all__ = ["DxfFloor", "read_dxf"]

#: $INSUNITS code -> metres per drawing unit.
UNITS = {0: 1.0, 1: 0.0254, 2: 0.3048, 4: 0.001, 5: 0.01, 6: 1.0, 7: 1000.0, 14: 0.1, 8: 2.54e-8, 9: 2.54e-5}
#: Chord tolerance for curves, as a share of the drawing's size.
_FLATTEN_SHARE = 1e-4
#: ezdxf paths hold arcs as cubic Beziers, off the circle by up to 2.7e-4 of the
#: radius (a quarter circle, whose radius is at most the drawing's size): the
#: growth that covers a curve is the chord tolerance plus this share of the size.
_BEZIER_SHARE = 3e-4


@dataclass(frozen=True, slots=True)
class DxfFloor:
    """What :func:`read_dxf` made: outlines (u, counter-clockwise), circles,
    the drawing's extent and its metres per unit; ``entities`` counts what
    was read, by DXF type."""

    outlines: tuple[tuple[Point, ...], ...]
    circles: tuple[CircleObstacle, ...]
    bounds: tuple[float, float, float, float]
    meters_per_unit: float
    entities: dict[str, int]

    @property
    def vertices(self) -> int:
        return sum(len(v) for v in self.outlines)


def _entities(space, layers: set[str] | None) -> Iterable:
    for e in space:
        if e.dxftype() == "INSERT":
            try:
                yield from _entities(list(e.virtual_entities()), layers)
            except Exception:  # a block ezdxf cannot explode is skipped, not fatal
                continue
            continue
        if layers is None or e.dxf.get("layer", "0") in layers:
            yield e


def _flat(path, tol: float) -> tuple[list[Point], bool]:
    pts = [(float(v.x), float(v.y)) for v in path.flattening(distance=tol)]
    curved = any(getattr(c, "type", None) is not None and c.type.name != "LINE_TO" for c in path.commands())
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts.pop()
    return pts, curved


def read_dxf(path: str | os.PathLike, layers: Sequence[str] = (), wall_thickness: float = 0.0) -> DxfFloor:
    """Obstacles of the DXF file at ``path`` on ``layers`` (see the module).

    Raises :class:`MapError` for an unreadable file, a layer the drawing does
    not have, lines without a ``wall_thickness`` > 0, or nothing to import.
    """
    import ezdxf
    from ezdxf import bbox as dxfbbox
    from ezdxf import path as dxfpath

    source = os.fspath(path)
    if not os.path.isfile(source):
        raise MapError(source, "", "file not found")
    try:
        doc = ezdxf.readfile(source)
    except (OSError, ezdxf.DXFError) as err:
        raise MapError(source, "", f"not a readable DXF file ({type(err).__name__}: {err})") from None
    known = {layer.dxf.name for layer in doc.layers}
    wanted = set(layers) if layers else None
    if wanted is not None:
        missing = sorted(wanted - known)
        if missing:
            raise MapError(
                source, "layer", f"no layer {missing[0]!r} in the drawing (it has: {', '.join(sorted(known))})"
            )
    msp = doc.modelspace()
    entities = list(_entities(msp, wanted))
    extent = dxfbbox.extents(entities)
    size = max(extent.size.x, extent.size.y) if extent.has_data else 1.0
    tol = max(size, 1e-9) * _FLATTEN_SHARE
    grow = tol + max(size, 1e-9) * _BEZIER_SHARE  # covers the true curve
    shapes: list[shapely.Geometry] = []
    circles: list[CircleObstacle] = []
    walls: list[tuple[shapely.LineString, float]] = []  # centre line, extra width for a flattened curve
    counts: dict[str, int] = {}
    for e in entities:
        kind = e.dxftype()
        if kind == "CIRCLE":
            c = e.dxf.center
            circles.append(CircleObstacle(f"circle {len(circles) + 1}", (float(c.x), float(c.y)), float(e.dxf.radius)))
        elif kind in ("LWPOLYLINE", "POLYLINE"):
            if kind == "POLYLINE" and not (e.is_2d_polyline):
                continue
            p = dxfpath.make_path(e)
            pts, curved = _flat(p, tol)
            if e.closed and len(pts) >= 3:
                poly = shapely.Polygon(pts).buffer(0)
                shapes.append(poly.buffer(grow, join_style="mitre") if curved else poly)
            elif len(pts) >= 2:
                walls.append((shapely.LineString(pts + ([pts[0]] if e.closed else [])), grow if curved else 0.0))
            else:
                continue
        elif kind == "HATCH":
            parts = []
            for p in dxfpath.from_hatch(e):
                pts, curved = _flat(p, tol)
                if len(pts) >= 3:
                    poly = shapely.Polygon(pts).buffer(0)
                    parts.append(poly.buffer(grow, join_style="mitre") if curved else poly)
            if not parts:
                continue
            merged = shapely.union_all(parts)
            shapes.append(shapely.union_all([shapely.Polygon(g.exterior) for g in _polygons(merged)]))
        elif kind == "LINE":
            a, b = e.dxf.start, e.dxf.end
            walls.append((shapely.LineString([(a.x, a.y), (b.x, b.y)]), 0.0))
        elif kind in ("ARC", "ELLIPSE", "SPLINE"):
            p = dxfpath.make_path(e)
            pts, _ = _flat(p, tol)
            start, end = p.start, p.end
            closed = kind != "ARC" and abs(start.x - end.x) + abs(start.y - end.y) <= tol * 1e-6
            if closed and len(pts) >= 3:
                shapes.append(shapely.Polygon(pts).buffer(0).buffer(grow, join_style="mitre"))
            elif len(pts) >= 2:
                walls.append((shapely.LineString(pts), grow))
            else:
                continue
        else:
            continue
        counts[kind] = counts.get(kind, 0) + 1
    if walls:
        if not wall_thickness > 0:
            raise MapError(
                source, "wall-thickness", f"the drawing has {len(walls)} lines or arcs: give --wall-thickness > 0"
            )
        for w, extra in walls:
            if w.length > 0:
                shapes.append(w.buffer(wall_thickness / 2 + extra, cap_style="square", join_style="mitre"))
    if not shapes and not circles:
        where = f" on layer(s) {', '.join(sorted(wanted))}" if wanted else ""
        raise MapError(source, "", f"nothing to import{where}: no polylines, circles, arcs, hatches or lines")
    # Circles that touch anything become polygons (their circumscribed 64-gon) and merge.
    loose: list[CircleObstacle] = []
    discs = [shapely.Point(c.center).buffer(c.radius / math.cos(math.pi / 64), quad_segs=16) for c in circles]
    all_shapes = shapes + discs
    tree = shapely.STRtree(all_shapes)
    for k, c in enumerate(circles):
        hits = tree.query(discs[k], predicate="intersects")
        if len(hits) > 1:
            continue
        loose.append(c)
    touching = shapes + [d for k, d in enumerate(discs) if circles[k] not in loose]
    outlines: list[tuple[Point, ...]] = []
    if touching:
        merged = shapely.union_all(touching)
        for poly in _polygons(merged):
            for piece in split_holes(shapely.simplify(poly, 0.0)):
                coords = list(piece.exterior.coords)[:-1]
                outlines.append(tuple((float(x), float(y)) for x, y in coords))
    every = [shapely.Polygon(o) for o in outlines] + [shapely.Point(c.center).buffer(c.radius) for c in loose]
    x0, y0, x1, y1 = shapely.union_all(every).bounds
    mpu = UNITS.get(int(doc.header.get("$INSUNITS", 0)), 1.0)
    names = [CircleObstacle(f"circle {k + 1}", c.center, c.radius) for k, c in enumerate(loose)]
    return DxfFloor(tuple(outlines), tuple(names), (x0, y0, x1, y1), mpu, counts)


def _polygons(geom) -> list[shapely.Polygon]:
    if isinstance(geom, shapely.Polygon):
        return [geom] if geom.area > 0 else []
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, shapely.Polygon) and g.area > 0]
