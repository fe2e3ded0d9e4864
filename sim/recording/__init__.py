"""Rerun recordings of simulated runs: the one package in arcpath that calls rerun.

A run is written headless to an ``.rrd`` file that the Rerun viewer (``rerun
FILE.rrd``) replays. Lengths are scene units (u), times seconds (s) on the
``sim_time`` duration timeline, angles radians.

What a recording holds (entity paths):

* static: ``world`` (a y-flip so +y points up in the 2D view),
  ``world/bounds``, ``world/obstacles/<name>``, ``world/hazard`` (obstacles
  grown by the clearance, display only), ``world/points``, ``world/plan``,
  ``plan/time`` (planned time, s, a static scalar) and ``plan/summary``;
* per physics step on ``sim_time``: ``world/robot`` (centre, radius),
  ``world/robot/heading``, ``metrics/<name>`` for every trace series;
* ``world/trail/<k>``: the driven path as polylines, one entity per
  :attr:`RecordingParams.trail_segment_points` trail points, each growing
  every :attr:`RecordingParams.trail_update_points` points (the file grows
  linearly with the run);
* events: ``events`` (TextLog, WARN) and ``world/events`` (markers);
* a default blueprint: the world beside the time series and the event log.

:class:`RunRecorder` writes under a temporary name and renames the file when
the run ends: ``finish()`` gives the final name, ``abort()`` a
``<stem>.partial.rrd`` one. :func:`read_recording` reads a file back (from the
file, not from memory) for tests and reports.

Modules: :mod:`.names` (file and entity names), :mod:`.geometry` and
:mod:`.style` (what is drawn, no rerun), :mod:`.blueprint` (the view
layout), :mod:`.writer` (:class:`RunRecorder`), :mod:`.reader`
(:func:`read_recording`) and :mod:`.viewer` (:func:`replay`).
"""

from __future__ import annotations

from ..types import STEP_KEYS
from .names import SIM_TIMELINE, default_recording_path, sanitize_name
from .reader import RecordingSummary, TextRow, read_recording
from .viewer import ReplayError, replay, viewer_command
from .writer import RecordingParams, RunRecorder

__all__ = [
    "SIM_TIMELINE",
    "STEP_KEYS",
    "RecordingParams",
    "RecordingSummary",
    "ReplayError",
    "RunRecorder",
    "TextRow",
    "default_recording_path",
    "read_recording",
    "replay",
    "sanitize_name",
    "viewer_command",
]
