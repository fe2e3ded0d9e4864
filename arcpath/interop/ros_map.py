"""ROS ``map_server`` maps (a YAML file and its image) as occupancy grids.

The YAML keys are map_server's: ``image`` (a path, relative to the YAML
file), ``resolution`` (m per cell), ``origin`` [x, y, yaw] (m, m, rad: the
lower-left corner of the lower-left cell), ``negate`` (0 or 1),
``occupied_thresh`` and ``free_thresh`` (in [0, 1], default 0.65 and 0.196)
and ``mode`` (``trinary``, the default, ``scale`` or ``raw``).

Cells are classified as ROS 2's map_server (nav2_map_server ``map_io``)
does: a pixel's shade is the mean of its colour channels over the largest
sample value (in trinary mode an alpha channel is averaged in), its
occupancy is ``1 - shade`` (``shade`` when negated), and then

- trinary: occupied if ``occupied_thresh < occ``, free if ``occ < free_thresh``, else unknown;
- scale: unknown where the pixel is not opaque, then as trinary, and the
  values between the thresholds (1..99) count as unknown here;
- raw: the value ``round(255 * shade)`` is a percentage when in 0..100
  (compared with the thresholds like ``occ``), unknown otherwise.

Occupied cells are blocked, free cells are not, and unknown cells are
blocked unless ``unknown_blocked=False``. The grid is in the map image's
own frame (origin at ``origin``'s x, y); a non-zero yaw turns it about that
point, which :func:`~arcpath.interop.scene_import.import_map` applies.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import MapError
from .pgm import read_pgm
from .trace import Grid

__all__ = ["MODES", "RosMap", "classify", "read_ros_map"]

MODES = ("trinary", "scale", "raw")
#: map_server's cell values.
FREE, OCCUPIED, UNKNOWN = 0, 100, -1
_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")


@dataclass(frozen=True, slots=True)
class RosMap:
    """A map_server map: its YAML values and the cell values map_server gives.

    ``values[r, c]`` is -1 (unknown) or 0..100 (row 0 the top of the image).
    """

    image: str
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str
    values: np.ndarray

    def grid(self, unknown_blocked: bool = True) -> Grid:
        """The cells as a :class:`Grid` in metres: occupied, unknown (unless
        ``unknown_blocked`` is False) and, in scale mode, the in-between
        values are blocked."""
        v = self.values
        if self.mode == "raw":
            occ = v.astype(float) / 100.0
            known = v >= 0
            occupied = known & (self.occupied_thresh < occ)
            free = known & (occ < self.free_thresh)
        else:
            occupied = v == OCCUPIED
            free = v == FREE
        blocked = occupied | (~free & unknown_blocked)
        return Grid(blocked, (self.origin[0], self.origin[1]), self.resolution)


def classify(
    channels: np.ndarray,
    maxval: int,
    alpha: np.ndarray | None,
    *,
    mode: str = "trinary",
    negate: bool = False,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
) -> np.ndarray:
    """map_server's cell values (int8: -1 unknown, 0..100) of an image.

    ``channels`` is (rows, columns, k) colour samples (k = 1 for grey,
    3 for RGB) in 0..``maxval``; ``alpha`` the alpha samples or None.

    >>> classify(np.array([[[0], [205], [254]]]), 255, None).tolist()
    [[100, -1, 0]]
    """
    c = channels.astype(float)
    if c.shape[2] == 1:
        c = np.repeat(c, 3, axis=2)  # map_server reads grey as equal red, green and blue
    if mode == "trinary" and alpha is not None:
        c = np.concatenate([c, alpha.astype(float)[:, :, None]], axis=2)
    shade = c.sum(axis=2) / c.shape[2] / maxval
    occ = shade if negate else 1.0 - shade
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        pct = np.round(shade * 255)
        ok = (pct >= FREE) & (pct <= OCCUPIED)
        out[ok] = pct[ok].astype(np.int8)
        return out
    occupied = occupied_thresh < occ
    free = occ < free_thresh
    out[occupied] = OCCUPIED
    out[free & ~occupied] = FREE
    if mode == "scale":
        between = ~occupied & ~free
        ratio = (occ[between] - free_thresh) / (occupied_thresh - free_thresh)
        out[between] = np.rint(ratio * 100.0).astype(np.int8)
        if alpha is not None:
            out[alpha != maxval] = UNKNOWN
    return out


def _load_yaml(path: str) -> dict:
    import yaml

    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except FileNotFoundError:
        raise MapError(path, "", "file not found") from None
    except IsADirectoryError:
        raise MapError(path, "", "is a directory, not a map file") from None
    except UnicodeDecodeError:
        raise MapError(path, "", "not UTF-8 text") from None
    except OSError as err:
        raise MapError(path, "", f"cannot read: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        where = getattr(err, "problem_mark", None)
        line = f" at line {where.line + 1}" if where is not None else ""
        raise MapError(path, "", f"invalid YAML{line}") from None
    if not isinstance(data, dict):
        raise MapError(path, "", "expected a YAML mapping with image, resolution and origin")
    return data


def _number(source: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapError(source, key, f"expected a finite number, got {value!r}")
    return float(value)


def _read_image(path: str, source: str) -> tuple[np.ndarray, int, np.ndarray | None]:
    """Colour channels (rows, columns, k), maxval and alpha (or None) of the map image."""
    if not os.path.isfile(path):
        raise MapError(source, "image", f"image file not found: {path}")
    if path.lower().endswith((".pgm", ".pnm")):
        samples, maxval = read_pgm(path)
        return samples[:, :, None], maxval, None
    try:
        from PIL import Image

        with Image.open(path) as opened:
            opened.load()
            im: Image.Image = opened
            if im.mode == "P":
                im = im.convert("RGBA" if "transparency" in im.info else "RGB")
            elif im.mode == "1":
                im = im.convert("L")
            arr = np.asarray(im)
            mode = im.mode
    except MapError:
        raise
    except Exception as err:  # Pillow raises many types for a bad file
        raise MapError(path, "", f"cannot read the image: {err}") from None
    if mode in ("L", "I;16", "I;16B", "I;16L", "I"):
        maxval = 255 if mode == "L" else 65535
        return arr.reshape(arr.shape[0], arr.shape[1], 1), maxval, None
    if mode in ("LA", "RGBA", "RGB"):
        if mode == "RGB":
            return arr, 255, None
        return arr[:, :, :-1], 255, arr[:, :, -1]
    raise MapError(path, "", f"unsupported image mode {mode!r} (use a grey, RGB or RGBA image)")


def read_ros_map(path: str | os.PathLike) -> RosMap:
    """Read a map_server YAML file and its image; :class:`MapError` (one
    line naming the file and the key) for anything map_server would not load
    (the yaw is kept in :attr:`RosMap.origin`)."""
    source = os.fspath(path)
    data = _load_yaml(source)
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise MapError(source, str(unknown[0]), f"unknown key (known: {', '.join(_KEYS)})")
    if "image" not in data:
        raise MapError(source, "image", "missing: the map's image file is required")
    image = data["image"]
    if not isinstance(image, str) or not image:
        raise MapError(source, "image", f"expected a file name, got {image!r}")
    for key in ("resolution", "origin"):
        if key not in data:
            raise MapError(source, key, "missing")
    resolution = _number(source, "resolution", data["resolution"])
    if resolution <= 0:
        raise MapError(source, "resolution", f"must be > 0 (metres per cell), got {resolution:g}")
    origin = data["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise MapError(source, "origin", f"expected [x, y, yaw], got {origin!r}")
    ox, oy, yaw = (_number(source, "origin", v) for v in origin)
    negate = data.get("negate", 0)
    if negate not in (0, 1) or (not isinstance(negate, (bool, int))):
        raise MapError(source, "negate", f"expected 0 or 1, got {negate!r}")
    occ = _number(source, "occupied_thresh", data.get("occupied_thresh", 0.65))
    free = _number(source, "free_thresh", data.get("free_thresh", 0.196))
    for key, value in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise MapError(source, key, f"must be in [0, 1], got {value:g}")
    if not free < occ:
        raise MapError(source, "free_thresh", f"{free:g} must be below occupied_thresh {occ:g}")
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise MapError(source, "mode", f"expected one of {', '.join(MODES)}, got {mode!r}")
    image_path = image if os.path.isabs(image) else os.path.join(os.path.dirname(source), image)
    channels, maxval, alpha = _read_image(image_path, source)
    values = classify(channels, maxval, alpha, mode=mode, negate=bool(negate), occupied_thresh=occ, free_thresh=free)
    return RosMap(image_path, resolution, (ox, oy, yaw), bool(negate), occ, free, mode, values)
