"""Netpbm greymap (PGM, ``P2`` text and ``P5`` binary) reading, ours.

Netpbm's rules: a header of whitespace-separated fields (magic, width,
height, maxval), ``#`` comments to the end of a line anywhere in it, one
whitespace byte before binary data, samples of 1 byte (maxval < 256) or
2 bytes big-endian. Row 0 is the top of the image.
"""

from __future__ import annotations

import numpy as np

from .errors import MapError

__all__ = ["parse_pgm", "read_pgm"]

#: Largest image accepted (pixels): 20000 x 20000.
MAX_PIXELS = 400_000_000


def _header(data: bytes, source: str) -> tuple[list[int], int, bytes]:
    """Magic (as 2 or 5), width, height, maxval, and the offset of the data."""
    if data[:2] not in (b"P2", b"P5"):
        raise MapError(source, "", f"not a PGM image (expected P2 or P5, got {data[:2]!r})")
    fields: list[int] = []
    pos = 2
    n = len(data)
    while len(fields) < 3:
        while pos < n and data[pos : pos + 1].isspace():
            pos += 1
        if pos < n and data[pos : pos + 1] == b"#":
            while pos < n and data[pos : pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < n and data[pos : pos + 1].isdigit():
            pos += 1
        if start == pos:
            what = ("width", "height", "maxval")[len(fields)]
            got = "end of file" if pos >= n else repr(data[pos : pos + 10])
            raise MapError(source, "header", f"truncated or bad PGM header: expected the {what}, got {got}")
        fields.append(int(data[start:pos]))
    if pos >= n or not data[pos : pos + 1].isspace():
        raise MapError(source, "header", "truncated PGM header: no whitespace after maxval")
    return fields, pos + 1, data[1:2]


def parse_pgm(data: bytes, source: str = "<bytes>") -> tuple[np.ndarray, int]:
    """The samples (rows, columns; uint16) and maxval of PGM ``data``.

    Raises :class:`MapError` for anything that is not a whole PGM image.

    >>> img, maxval = parse_pgm(b"P2 2 1 255 0 255")
    >>> img.tolist(), maxval
    ([[0, 255]], 255)
    """
    (width, height, maxval), offset, kind = _header(data, source)
    if width < 1 or height < 1:
        raise MapError(source, "header", f"image must be at least 1 x 1 pixels, got {width} x {height}")
    if width * height > MAX_PIXELS:
        raise MapError(source, "header", f"too large: {width} x {height} pixels (limit {MAX_PIXELS})")
    if not 0 < maxval < 65536:
        raise MapError(source, "header", f"maxval must be in 1..65535, got {maxval}")
    count = width * height
    if kind == b"5":
        size = 1 if maxval < 256 else 2
        body = data[offset : offset + count * size]
        if len(body) < count * size:
            raise MapError(
                source,
                "",
                f"truncated PGM: {len(body)} bytes of pixel data, expected {count * size} ({width} x {height})",
            )
        samples = np.frombuffer(body, dtype=np.uint8 if size == 1 else ">u2").astype(np.uint16)
    else:
        text = data[offset:].split()
        if len(text) < count:
            raise MapError(source, "", f"truncated PGM: {len(text)} samples, expected {count} ({width} x {height})")
        try:
            samples = np.array([int(t) for t in text[:count]], dtype=np.int64)
        except ValueError:
            raise MapError(source, "", "bad PGM: a sample is not a whole number") from None
        if samples.min() < 0 or samples.max() > maxval:
            raise MapError(source, "", f"bad PGM: samples must be in 0..{maxval}")
        samples = samples.astype(np.uint16)
    if samples.max(initial=0) > maxval:
        raise MapError(source, "", f"bad PGM: samples must be in 0..{maxval}")
    return samples.reshape(height, width), maxval


def read_pgm(path: str) -> tuple[np.ndarray, int]:
    """The samples and maxval of the PGM file at ``path`` (see :func:`parse_pgm`)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except FileNotFoundError:
        raise MapError(path, "", "image file not found") from None
    except OSError as err:
        raise MapError(path, "", f"cannot read: {err.strerror or err}") from None
    return parse_pgm(data, path)
