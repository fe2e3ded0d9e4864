"""Fixtures shared by the test modules (append new ones; don't reorganise)."""

from __future__ import annotations

from pathlib import Path

from planner.scene import Scene

__all__ = ["REPO", "SEED_SCENE", "seed_scene"]

#: The repository root.
REPO = Path(__file__).resolve().parents[1]

#: The seed paper's scene file.
SEED_SCENE = REPO / "scenes" / "cumcm2012.toml"


def seed_scene() -> Scene:
    """The seed scene, freshly loaded from :data:`SEED_SCENE`."""
    from planner.scene_io import load_scene

    return load_scene(SEED_SCENE)
