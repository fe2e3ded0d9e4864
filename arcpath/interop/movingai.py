"""MovingAI benchmark grid maps (``.map``) as occupancy grids.

The format (movingai.com/benchmarks/formats.html)::

    type octile
    height H
    width W
    map
    ...H lines of W characters...

``@``, ``O``, ``T`` and ``W`` are blocked (out of bounds, trees, water);
``.``, ``G`` and ``S`` (swamp) are passable. Row 0 is the top (the largest y);
each cell is ``cell`` scene units square, the lower-left corner at (0, 0).
"""

from __future__ import annotations

import os

import numpy as np

from .errors import MapError
from .trace import Grid

__all__ = ["BLOCKED", "PASSABLE", "parse_movingai", "read_movingai"]

BLOCKED = "@OTW"
PASSABLE = ".GS"
#: Largest map accepted (cells).
MAX_CELLS = 400_000_000


def parse_movingai(text: str, source: str = "<string>", cell: float = 1.0) -> Grid:
    """The grid of MovingAI map ``text``; :class:`MapError` naming the line otherwise.

    >>> g = parse_movingai("type octile\\nheight 2\\nwidth 3\\nmap\\n@..\\n..T\\n")
    >>> g.blocked.astype(int).tolist(), g.bounds
    ([[1, 0, 0], [0, 0, 1]], (0.0, 0.0, 3.0, 2.0))
    """
    lines = text.splitlines()
    header: dict[str, str] = {}
    k = 0
    while k < len(lines) and lines[k].strip() != "map":
        parts = lines[k].split()
        if len(parts) != 2 or parts[0] not in ("type", "height", "width"):
            raise MapError(
                source,
                f"line {k + 1}",
                f"expected 'type octile', 'height H', 'width W' or 'map', got {lines[k][:40]!r}",
            )
        header[parts[0]] = parts[1]
        k += 1
    for key in ("type", "height", "width"):
        if key not in header:
            raise MapError(source, key, "missing from the header (type octile, height, width, map)")
    if k >= len(lines):
        raise MapError(source, "map", "missing: the line 'map' before the cells")
    if header["type"] != "octile":
        raise MapError(source, "type", f"expected octile, got {header['type']!r}")
    dims = {}
    for key in ("height", "width"):
        try:
            dims[key] = int(header[key])
        except ValueError:
            raise MapError(source, key, f"expected a whole number, got {header[key]!r}") from None
        if dims[key] < 1:
            raise MapError(source, key, f"must be >= 1, got {dims[key]}")
    h, w = dims["height"], dims["width"]
    if h * w > MAX_CELLS:
        raise MapError(source, "", f"too large: {w} x {h} cells (limit {MAX_CELLS})")
    rows = lines[k + 1 : k + 1 + h]
    if len(rows) < h:
        raise MapError(source, "map", f"truncated: {len(rows)} rows of the {h} the header gives")
    blocked = np.zeros((h, w), dtype=bool)
    allowed = set(BLOCKED + PASSABLE)
    for r, row in enumerate(rows):
        if len(row) != w:
            raise MapError(source, f"line {k + 2 + r}", f"expected {w} cells, got {len(row)}")
        bad = set(row) - allowed
        if bad:
            ch = sorted(bad)[0]
            raise MapError(
                source,
                f"line {k + 2 + r}",
                f"unknown cell {ch!r} at column {row.index(ch) + 1} (blocked: {BLOCKED}, passable: {PASSABLE})",
            )
        blocked[r] = np.isin(
            np.frombuffer(row.encode("ascii"), dtype=np.uint8), np.frombuffer(BLOCKED.encode(), dtype=np.uint8)
        )
    return Grid(blocked, (0.0, 0.0), cell)


def read_movingai(path: str | os.PathLike, cell: float = 1.0) -> Grid:
    """Read the MovingAI map at ``path`` (see :func:`parse_movingai`)."""
    source = os.fspath(path)
    try:
        with open(source, encoding="ascii") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise MapError(source, "", "file not found") from None
    except UnicodeDecodeError:
        raise MapError(source, "", "not a MovingAI map (not ASCII text)") from None
    except OSError as err:
        raise MapError(source, "", f"cannot read: {err.strerror or err}") from None
    return parse_movingai(text, source, cell)
