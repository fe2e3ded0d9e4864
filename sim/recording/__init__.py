"""Rerun recordings of simulated runs: the one package in arcpath that calls rerun.

A run is written headless to an ``.rrd`` file that the Rerun viewer (``rerun
FILE.rrd``) replays. Lengths are scene units (u), times seconds (s) on the
``sim_time`` duration timeline, angles radians.

What a recording holds (entity paths). The map is the plane z = 0 of a
right-handed, z-up 3D space (``world`` holds ``ViewCoordinates``, no
transform), so positions are scene coordinates:

* static: ``world/bounds``, ``world/obstacles/<name>``, ``world/points``
  (at z = 0), ``world/plan``, ``world/hazard`` (obstacles grown by the
  clearance; the plan, the trail and the hazard outlines are layered just under z = 0, see
  :func:`.writer.layer_step`), ``plan/time`` (planned time, s, a static scalar)
  and ``plan/summary`` (a Markdown text: route, objective, disturbance,
  logged again with the outcome at the end);
* per physics step on ``sim_time``: ``world/robot`` (``Points3D`` at z = 0,
  drawn at a fixed screen size), ``metrics/<name>`` for every trace series,
  ``plots/turn_radius_log10`` (display only); ``world/robot/heading`` every
  :attr:`RecordingParams.heading_stride` steps and at the last; the display
  lines ``limits/speed`` (the speed limit where it changes),
  ``limits/clearance`` and ``limits/cross_track`` (the tracking tolerance),
  under ``limits/`` so the viewer draws them under their series;
* ``world/trail/<k>``: the driven path as polylines, one entity per
  :attr:`RecordingParams.trail_segment_points` trail points, each growing
  every :attr:`RecordingParams.trail_update_points` points (the file grows
  linearly with the run);
* events: ``events`` (TextLog: waypoints and the goal INFO, collision and
  fault ERROR, the rest WARN; last, ``run complete`` or ``run stopped``) and
  ``world/events`` (markers for all but the goal and the waypoints, labelled
  where no worse event's label is near);
* a default blueprint built for the run (:mod:`.blueprint`): the map beside
  whole-run time series, the plan summary and the event log; sent when the
  run starts and again, its plot ranges fitted to the run, when it ends.

:mod:`.fleet` writes a fleet's run (:func:`.fleet.record_fleet`) on the same
map, with the trails written by the same :class:`.writer.TrailWriter`.

The static content is flushed to the file before the first step, so a viewer
streaming the file shows the complete map first. The steps are buffered and
written in blocks of :attr:`RecordingParams.block_seconds` of simulated time
(one chunk per entity and block, far cheaper than one per simulator batch);
``finish()`` and ``abort()`` write what is still buffered.

:class:`RunRecorder` writes under a temporary name and renames the file when
the run ends: ``finish()`` gives the final name, ``abort()`` a
``<stem>.partial.rrd`` one. :func:`read_recording` reads a file back (from the
file, not from memory) for tests and reports.

Modules: :mod:`.names` (file and entity names), :mod:`.geometry` and
:mod:`.style` (what is drawn, no rerun), :mod:`.blueprint` (the view
layout), :mod:`.writer` (:class:`RunRecorder`), :mod:`.reader`
(:func:`read_recording`), :mod:`.viewer` (:func:`replay`) and :mod:`.look`
(a headless viewer's report and screenshots).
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
