"""Looking at a recording the way a user does: in a headless Rerun viewer.

:func:`look` opens an ``.rrd`` file in a headless viewer (rerun's
experimental ``ViewerClient``, rerun-sdk 0.41), waits until the file is
loaded, and returns what the viewer reports (its views with any error
reports, its log, the ``sim_time`` range) and PNG screenshots of the whole
viewer at given times. ``tests/test_viewer.py`` asserts on it and
``bench/viewer_screenshots.py`` makes the README's screenshots with it.

The headless renderer needs Vulkan (software Vulkan is enough: Debian's
``mesa-vulkan-drivers``); :func:`has_vulkan` says whether a driver is
installed. The viewer process inherits the environment: point ``HOME`` and
the ``XDG_*`` directories at a scratch directory to keep its files out of
the user's.
"""

from __future__ import annotations

import glob
import os
import pathlib
import socket
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from .names import SIM_TIMELINE
from .viewer import ReplayError, rerun_executable

__all__ = ["VULKAN_ICD_GLOBS", "ViewReport", "ViewerLook", "has_vulkan", "look"]

#: Where Vulkan loaders find installed drivers (ICD manifests) on Linux.
VULKAN_ICD_GLOBS = ("/usr/share/vulkan/icd.d/*.json", "/etc/vulkan/icd.d/*.json")


def has_vulkan() -> bool:
    """Whether a Vulkan driver manifest is installed (Linux paths; True elsewhere is not assumed)."""
    return any(glob.glob(pattern) for pattern in VULKAN_ICD_GLOBS)


@dataclass(frozen=True, slots=True)
class ViewReport:
    """One view as the viewer shows it: ``reports`` are its error/warning reports (empty when it draws fine)."""

    name: str
    view_class: str
    origin: str
    visible: bool
    reports: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class ViewerLook:
    """What the headless viewer reported about one recording.

    Attributes
    ----------
    views : tuple of ViewReport
    time_range : (start, end) in ns, or None
        The ``sim_time`` timeline's range as loaded.
    logs : tuple of (level, target, message)
        The viewer's log.
    screenshots : mapping time (s) -> PNG bytes
        The whole viewer (1920 x 1080) with the time cursor at that time.
    screenshot_retries : int
        Screenshot requests that timed out and were made again (a loaded
        machine with software Vulkan); each leaves an ERROR in ``logs`` from
        ``egui_kittest`` saying the screenshot timed out.
    """

    views: tuple[ViewReport, ...]
    time_range: tuple[int, int] | None
    logs: tuple[tuple[str, str, str], ...]
    screenshots: Mapping[float, bytes]
    screenshot_retries: int = 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def look(
    path: str | os.PathLike,
    times: Iterable[float] = (),
    *,
    executable: str | None = None,
    load_timeout: float = 60.0,
    settle: float = 2.0,
    attempts: int = 4,
) -> ViewerLook:
    """Open ``path`` in a headless viewer; screenshot it at each of ``times`` (s on ``sim_time``).

    Parameters
    ----------
    path : an ``.rrd`` file
    times : s
        Where to put the time cursor (paused) for each screenshot.
    executable : the ``rerun`` CLI; defaults to the one beside this Python
    load_timeout : s
        How long to wait for the ``sim_time`` timeline to stop growing.
    settle : s
        Wait after moving the cursor before each screenshot (software Vulkan is slow).
    attempts : int
        Tries per screenshot: a request that times out is made again, after a
        longer wait, up to this many times; the last timeout propagates.

    Raises
    ------
    ReplayError
        No viewer executable, or no Vulkan driver.
    """
    from rerun.experimental import ViewerClient  # the viewer client loads only here

    path = pathlib.Path(path)
    if not path.is_file():
        raise ReplayError(f"{path}: no such recording")
    exe = executable or rerun_executable()
    if exe is None:
        raise ReplayError("the `rerun` viewer is not installed here (pip install 'rerun-sdk>=0.41,<0.42')")
    if not has_vulkan():
        raise ReplayError("no Vulkan driver here: the headless viewer needs one (Debian: mesa-vulkan-drivers)")
    viewer = ViewerClient.spawn(headless=True, port=_free_port(), hide_welcome_screen=True, executable_path=exe)
    try:
        viewer.open(str(path))
        deadline = time.monotonic() + load_timeout
        last_end = None
        while time.monotonic() < deadline:  # loaded when the timeline stops growing
            state = viewer.get_state()
            ends = [tl.end for rec in state.recordings for tl in rec.timelines if tl.name == SIM_TIMELINE]
            if ends and ends[0] == last_end and not state.loading:
                break
            last_end = ends[0] if ends else None
            time.sleep(0.5)
        shots, retries = {}, 0
        for t in times:
            viewer.set_time(SIM_TIMELINE, duration=float(t), play_state="paused")
            for attempt in range(1, attempts + 1):
                time.sleep(settle * attempt)
                try:
                    shots[float(t)] = viewer.take_screenshot()
                    break
                except TimeoutError:
                    if attempt == attempts:
                        raise
                    retries += 1
        state = viewer.get_state()
        logs = tuple((e.level, e.target, e.message) for e in viewer.get_logs())
    finally:
        viewer.quit()
    ranges = [
        (int(tl.start), int(tl.end))
        for rec in state.recordings
        for tl in rec.timelines
        if tl.name == SIM_TIMELINE and tl.start is not None and tl.end is not None
    ]
    views = tuple(
        ViewReport(v.name, v.view_class, v.origin, bool(v.visible), tuple(str(r) for r in v.reports))
        for v in state.views
    )
    return ViewerLook(
        views=views,
        time_range=ranges[0] if ranges else None,
        logs=logs,
        screenshots=MappingProxyType(shots),
        screenshot_retries=retries,
    )
