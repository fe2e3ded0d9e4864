"""File and entity names of recordings: no rerun calls here.

:func:`sanitize_name` makes one safe file-name or entity-path part,
:func:`default_recording_path` the default ``logs/`` name of a run.
"""

from __future__ import annotations

import datetime as _dt
import os
import pathlib
import re
from collections.abc import Iterable, Sequence
from typing import overload

import numpy as np

__all__ = ["SIM_TIMELINE", "default_recording_path", "duration_ns", "partial_path", "sanitize_name", "unique_names"]

#: Name of the duration timeline every per-step row is logged on.
SIM_TIMELINE = "sim_time"

_SAFE_CHARS = re.compile(r"[^A-Za-z0-9_.-]")


def sanitize_name(name: str) -> str:
    """``name`` with every character outside ``[A-Za-z0-9_.-]`` replaced by ``_``.

    Never empty and never only dots, so it is safe as one file-name or
    entity-path part (it can hold no path separator).
    """
    safe = _SAFE_CHARS.sub("_", str(name))
    if not safe.strip("."):
        safe = safe.replace(".", "_") or "_"
    return safe


def default_recording_path(
    logs_dir: str | os.PathLike,
    scene_name: str,
    route_labels: Sequence[str],
    objective: str,
    now: _dt.datetime | None = None,
) -> pathlib.Path:
    """``<logs_dir>/<scene>-<route>-<objective>-<YYYYmmddTHHMMSSZ>.rrd``.

    Parameters
    ----------
    logs_dir : directory (not created here)
    scene_name, objective : str
        Sanitised with :func:`sanitize_name`.
    route_labels : sequence of str
        Route point labels, joined with no separator, then sanitised.
    now : datetime, optional
        The run's time; naive values are taken as UTC. Defaults to now.
    """
    if now is None:
        now = _dt.datetime.now(_dt.UTC)
    elif now.tzinfo is None:
        now = now.replace(tzinfo=_dt.UTC)
    stamp = now.astimezone(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    route = "".join(str(label) for label in route_labels)
    parts = [sanitize_name(scene_name), sanitize_name(route), sanitize_name(objective), stamp]
    return pathlib.Path(logs_dir) / ("-".join(parts) + ".rrd")


def partial_path(final_path: pathlib.Path) -> pathlib.Path:
    """Where an aborted run ends up: ``<stem>.partial.rrd`` next to ``final_path``."""
    stem = final_path.name.removesuffix(".rrd")
    return final_path.with_name(stem + ".partial.rrd")


def unique_names(names: Iterable[str]) -> list[str]:
    """Sanitised names, made distinct with ``-2``, ``-3``... suffixes."""
    out: list[str] = []
    seen: set[str] = set()
    for name in names:
        base = sanitize_name(name)
        candidate, k = base, 2
        while candidate in seen:
            candidate, k = f"{base}-{k}", k + 1
        seen.add(candidate)
        out.append(candidate)
    return out


@overload
def duration_ns(t: float) -> np.timedelta64: ...
@overload
def duration_ns(t: np.ndarray) -> np.ndarray: ...
def duration_ns(t: np.ndarray | float) -> np.ndarray | np.timedelta64:
    """Seconds to integer nanoseconds (rounded), as timedelta64[ns]
    (a numpy scalar for a float, an array for an array)."""
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")
