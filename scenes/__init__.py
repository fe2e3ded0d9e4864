"""Scenes bundled with arcpath, as package data.

``arcpath.scenes`` holds TOML scene files and, beside a scene, its task list
(``<name>.tasks.toml``: the seed paper's tasks and figures) and its fleet
(``<name>.fleet.toml``: AGVs for ``arcpath fleet``). :func:`bundled_scene_path`,
:func:`bundled_tasks_path` and :func:`bundled_fleet_path` find them by name
wherever arcpath is installed.
"""

from __future__ import annotations

import importlib.resources
import pathlib

__all__ = ["SEED_SCENE_NAME", "bundled_fleet_path", "bundled_scene_names", "bundled_scene_path", "bundled_tasks_path"]

#: The seed paper's floor (Guo, Shen & Zhu; CUMCM 2012 problem D).
SEED_SCENE_NAME = "cumcm2012"

#: File name endings of the files that accompany a scene.
_TASKS, _FLEET = ".tasks.toml", ".fleet.toml"


def _bundled(file_name: str, key: str) -> pathlib.Path:
    path = importlib.resources.files(__name__) / file_name
    if not path.is_file():
        raise KeyError(key)
    return pathlib.Path(str(path))


def bundled_scene_names() -> tuple[str, ...]:
    """Names (file stems) of the bundled scenes, sorted."""
    root = importlib.resources.files(__name__)
    return tuple(
        sorted(
            p.name.removesuffix(".toml")
            for p in root.iterdir()
            if p.name.endswith(".toml") and not p.name.endswith((_TASKS, _FLEET))
        )
    )


def bundled_scene_path(name: str = SEED_SCENE_NAME) -> pathlib.Path:
    """The file of the bundled scene ``name`` (a stem such as ``"cumcm2012"``).

    Raises
    ------
    KeyError : no bundled scene has that name
    """
    return _bundled(f"{name}.toml", name)


def bundled_tasks_path(name: str = SEED_SCENE_NAME) -> pathlib.Path:
    """The task list shipped with the bundled scene ``name`` (``<name>.tasks.toml``).

    Raises
    ------
    KeyError : that scene ships no task list
    """
    return _bundled(f"{name}{_TASKS}", name)


def bundled_fleet_path(name: str = SEED_SCENE_NAME) -> pathlib.Path:
    """The bundled fleet file ``<name>.fleet.toml`` (``arcpath fleet``; e.g. 8 AGVs on the seed floor).

    Raises
    ------
    KeyError : no bundled fleet has that name
    """
    return _bundled(f"{name}{_FLEET}", name)
