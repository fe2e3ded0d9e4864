"""Fixtures shared by the test modules (append new ones; don't reorganise)."""

from __future__ import annotations

import math
from pathlib import Path

from arcpath.planner.scene import Scene

__all__ = ["REPO", "SEED_SCENE", "seed_scene"]

#: The repository root.
REPO = Path(__file__).resolve().parents[1]

#: The seed paper's scene file.
SEED_SCENE = REPO / "scenes" / "cumcm2012.toml"


def seed_scene() -> Scene:
    """The seed scene, freshly loaded from :data:`SEED_SCENE`."""
    from arcpath.planner.scene_io import load_scene

    return load_scene(SEED_SCENE)


# --- hand-made line-arc paths (sim/controller tests) -------------------------

import math as _math

from arcpath.planner.geometry import Arc as _Arc
from arcpath.planner.geometry import Line as _Line
from arcpath.planner.geometry import Path as _Path

__all__ += ["build_path"]


def build_path(start: tuple[float, float], heading: float, pieces) -> _Path:
    """A G1 path from ``start`` (u) facing ``heading`` (rad), built from pieces
    ``("line", length)`` and ``("arc", radius, sweep)`` (u, rad; sweep > 0 turns
    left), each starting where and how the previous one ends."""
    x, y = float(start[0]), float(start[1])
    h = float(heading)
    segs = []
    for piece in pieces:
        if piece[0] == "line":
            length = float(piece[1])
            end = (x + length * _math.cos(h), y + length * _math.sin(h))
            segs.append(_Line((x, y), end))
            x, y = end
        elif piece[0] == "arc":
            radius, sweep = float(piece[1]), float(piece[2])
            side = 1.0 if sweep >= 0 else -1.0
            cx, cy = x - side * radius * _math.sin(h), y + side * radius * _math.cos(h)
            a0 = _math.atan2(y - cy, x - cx)
            arc = _Arc((cx, cy), radius, a0, sweep)
            segs.append(arc)
            x, y = arc.end
            h += sweep
        else:
            raise ValueError(f"unknown piece {piece!r}")
    return _Path(tuple(segs))


# --- the CLI in-process --------------------------------------------------------

__all__ += ["square_wrap_path"]


def square_wrap_path() -> _Path:
    """From (20, 90) heading +x, round three corners of the square (100..120)^2 at exactly 10 clearance."""
    return build_path(
        (20.0, 90.0),
        0.0,
        [
            ("line", 100.0),
            ("arc", 10.0, math.pi / 2),
            ("line", 20.0),
            ("arc", 10.0, math.pi / 2),
            ("line", 20.0),
            ("arc", 10.0, math.pi / 2),
            ("line", 60.0),
        ],
    )


__all__ += ["run_arcpath"]


def run_arcpath(argv: list[str]) -> tuple[int, str, str]:
    """Run ``arcpath argv`` in this process: ``(exit code, stdout, stderr)``.

    argparse's usage errors (``SystemExit``) give their code like any other exit.
    """
    import contextlib
    import io

    from arcpath.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exit_:
            rc = exit_.code
    return rc, out.getvalue(), err.getvalue()


# --- strict JSON -------------------------------------------------------------

__all__ += ["strict_json"]


def strict_json(text: str):
    """Parse JSON refusing the non-standard constants ``NaN``, ``Infinity`` and ``-Infinity``."""
    import json

    def bad(token):
        raise ValueError(f"non-strict JSON constant {token}")

    return json.loads(text, parse_constant=bad)


def route_points(scene: Scene, names) -> list[tuple[float, float]]:
    """Coordinates of the named points, in order (``names`` may be a string like "OAB")."""
    return [scene.point(n) for n in names]
