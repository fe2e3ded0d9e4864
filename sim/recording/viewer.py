"""Opening a recording in the Rerun viewer (``arcpath replay``)."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
from collections.abc import Mapping

from arcpath.planner.errors import EXIT_INPUT, ArcpathError

__all__ = ["ReplayError", "has_display", "replay", "rerun_executable", "viewer_command"]


class ReplayError(ArcpathError):
    """A recording cannot be shown here (missing file, no display, no viewer)."""

    exit_code = EXIT_INPUT


def rerun_executable() -> str | None:
    """The ``rerun`` CLI next to this Python (a venv), else on ``PATH``."""
    beside = pathlib.Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    if beside.is_file():
        return str(beside)
    return shutil.which("rerun")


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """False on Linux without ``DISPLAY``/``WAYLAND_DISPLAY``; assumed True elsewhere."""
    env = os.environ if env is None else env
    if sys.platform.startswith("linux"):
        return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))
    return True


def viewer_command(path: str | os.PathLike, *, web: bool = False, executable: str | None = None) -> list[str]:
    """The command line that opens ``path`` in the Rerun viewer (native, or web with ``web``)."""
    exe = executable or rerun_executable()
    if exe is None:
        raise ReplayError("the `rerun` viewer is not installed here (pip install 'rerun-sdk>=0.41,<0.42')")
    cmd = [exe, str(path)]
    if web:
        cmd.append("--web-viewer")
    return cmd


def replay(path: str | os.PathLike, *, web: bool = False) -> int:
    """Open a recording in the Rerun viewer and wait for it; returns the viewer's exit code.

    The native viewer needs a display: without one (Linux with neither
    ``DISPLAY`` nor ``WAYLAND_DISPLAY``) nothing is started and
    :class:`ReplayError` says how to view the file instead. ``web=True``
    serves the web viewer (it runs until interrupted).
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise ReplayError(f"{path}: no such recording")
    if not web and not has_display():
        raise ReplayError(
            f"no display here (DISPLAY and WAYLAND_DISPLAY are unset): run `rerun {path}` on a machine "
            f"with a display, or `arcpath replay {path} --web-viewer`"
        )
    return subprocess.call(viewer_command(path, web=web))
