"""One task end to end: plan a route, simulate the robot driving it, record the run.

This is the orchestration ``arcpath simulate``, ``arcpath demo`` and the tests
share: :func:`run_task` plans with :class:`planner.plan.Planner` (the
independent checker runs inside the plan), opens a :class:`~sim.recording.RunRecorder`
when asked for a recording, simulates, and finishes the recording, or aborts
it on any exception (Ctrl-C included) so the partial file keeps a
``.partial.rrd`` name. The exception then carries that file's path in its
``partial_recording`` attribute (and a note).

Units: lengths u, times s, speeds u/s.
"""

from __future__ import annotations

import math
import os
import pathlib
import re
import shutil
import time as _time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from arcpath.controllers.params import PursuitParams
from arcpath.files import nearest_existing, unwritable_reason
from arcpath.planner.errors import EXIT_INPUT, ArcpathError
from arcpath.planner.geometry import Point
from arcpath.planner.plan import Planner, PlanResult
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import check_robot_fits
from arcpath.sim.disturb import Disturbance
from arcpath.sim.params import RobotParams, SimParams
from arcpath.sim.run import check_followable, simulate, time_limit
from arcpath.sim.types import END_GOAL, OnlineStats, SimResult

__all__ = [
    "RECORDING_BYTES_PER_STEP",
    "RecordingPathError",
    "TaskResult",
    "check_recording_path",
    "json_safe",
    "online_line",
    "plural",
    "recording_budget",
    "run_task",
    "simulate_plan",
]


class RecordingPathError(ArcpathError):
    """The recording cannot be written where asked (checked before any work),
    or writing it failed during the run (the disk filled up)."""

    exit_code = EXIT_INPUT


#: Upper bound on a recording's size per physics step (bytes): measured
#: 195 B/step with the default :class:`~sim.recording.RecordingParams` (the
#: seed task O -> A: 23148 steps, 4.5 MB).
RECORDING_BYTES_PER_STEP: int = 256
#: Room a recording needs besides its steps (bytes): the scene, the plan, the
#: blueprint.
_RECORDING_BASE_BYTES = 1 << 20


def recording_budget(plan: PlanResult, sim: SimParams = SimParams()) -> int:
    """The most bytes the recording of ``plan`` can take: every physics step
    up to the run's time limit, at :data:`RECORDING_BYTES_PER_STEP`."""
    limit = time_limit(sim, plan.drive_time)
    return _RECORDING_BASE_BYTES + RECORDING_BYTES_PER_STEP * math.ceil(limit / sim.dt)


def check_recording_path(path: str | os.PathLike, needed_bytes: int = 0) -> pathlib.Path:
    """Check that a recording can be written to ``path``; returns it as a Path.

    The name must end in ``.rrd`` and must not be a directory; its directory
    (or, when that does not exist yet, the nearest existing ancestor, since
    the recorder creates missing directories) must be a directory in which a
    file can be created: a temporary file is made and removed, which also
    catches read-only file systems and the superuser's blind spots. Its file
    system must have ``needed_bytes`` free (see :func:`recording_budget`), so
    a full disk is found before the run, not after it.

    Raises
    ------
    RecordingPathError : one line naming the path and the problem
    """
    path = pathlib.Path(path)
    if path.suffix.lower() != ".rrd":
        raise RecordingPathError(f"{path}: a recording's file name must end in .rrd")
    if path.is_dir():
        raise RecordingPathError(f"{path}: is a directory, expected a file name ending in .rrd")
    existing = nearest_existing(path.parent)
    if not existing.is_dir():
        raise RecordingPathError(f"{path}: cannot create the recording's directory: {existing} is not a directory")
    reason = unwritable_reason(existing)
    if reason is not None:
        raise RecordingPathError(f"{path}: directory {existing} is not writable ({reason})")
    if path.exists() and not os.access(path, os.W_OK):
        raise RecordingPathError(f"{path}: exists and is not writable")
    free = shutil.disk_usage(existing).free
    if free < needed_bytes:
        raise RecordingPathError(
            f"{path}: not enough free space on {existing}: {free / 1e6:.1f} MB free, the recording may need "
            f"{needed_bytes / 1e6:.1f} MB"
        )
    return path


def json_safe(value: Any) -> Any:
    """``value`` as plain JSON types with every non-finite float (inf, nan) as None.

    Mappings become dicts (keys as str), tuples/lists/arrays lists, NumPy
    scalars Python numbers, paths strings. ``json.dumps(json_safe(v),
    allow_nan=False)`` always succeeds for the values arcpath produces.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if hasattr(value, "tolist"):  # NumPy scalars and arrays
        return json_safe(value.tolist())
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    raise TypeError(f"json_safe: cannot convert {type(value).__name__}")


def plural(n: int, word: str) -> str:
    """``"1 rollover"``, ``"3 rollovers"``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


@dataclass(frozen=True, slots=True)
class TaskResult:
    """A planned and simulated task.

    Attributes
    ----------
    plan : the checked plan (scene, route, objective, path, length u, time s)
    sim : the simulated run
    recording : path of the finished ``.rrd`` file, or None without recording
    wall_time : s of wall time for the whole task (plan, simulation, recording)
    """

    plan: PlanResult
    sim: SimResult
    recording: pathlib.Path | None
    wall_time: float

    @property
    def clean(self) -> bool:
        """Goal reached with no collision, rollover, overspeed or clearance violation."""
        return self.sim.clean

    @property
    def reached_goal(self) -> bool:
        """The robot came to rest at the goal."""
        return self.sim.reached_goal

    @property
    def collisions(self) -> int:
        """Contact episodes with an obstacle or the floor's edge."""
        return self.sim.collisions

    @property
    def rollovers(self) -> int:
        """Episodes of turning faster than v(rho) allows."""
        return self.sim.rollovers

    @property
    def min_clearance(self) -> float:
        """Least distance (u) from the robot's centre to any obstacle over the run."""
        return self.sim.min_clearance

    @property
    def time(self) -> float:
        """Simulated time (s) at the end of the run."""
        return self.sim.time

    @property
    def time_difference(self) -> float:
        """(simulated time - drive time) / drive time, dimensionless: how far the run
        is from the plan's time for this robot (:attr:`PlanResult.drive_time`).
        nan when the run did not reach the goal (a stopped run has no time to
        compare) or the plan takes 0 s."""
        planned = self.plan.drive_time
        if not self.sim.reached_goal or not planned > 0:
            return math.nan
        return (self.sim.time - planned) / planned

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second of the simulation (inf if unmeasurably fast)."""
        return self.sim.time / self.sim.wall_time if self.sim.wall_time > 0 else math.inf

    def failure_reason(self) -> str | None:
        """One line saying why the run is not clean, or None when it is."""
        r = self.sim
        if r.clean:
            return None
        counts = [
            plural(n, word)
            for n, word in (
                (r.collisions, "collision"),
                (r.rollovers, "rollover"),
                (r.overspeeds, "overspeed"),
                (r.clearance_violations, "clearance violation"),
            )
            if n
        ]
        if r.end_reason != END_GOAL:
            line = f"run not clean: {r.end_reason}: {r.end_detail}"
            return line + (f" ({', '.join(counts)})" if counts else "")
        first = next(e for e in r.events if e.kind in ("collision", "rollover", "overspeed", "clearance"))
        where = f"({first.position[0]:.2f}, {first.position[1]:.2f})"
        detail = ", ".join(f"{k} {_short(v)}" for k, v in first.details.items())
        return (
            f"run not clean: goal reached with {', '.join(counts)}; first: {first.kind} at t={first.t:.3f} s "
            f"at {where}" + (f" ({detail})" if detail else "")
        )

    def to_json(self) -> dict[str, Any]:
        """The JSON object ``arcpath simulate --json`` prints (strict JSON: no inf/nan)."""
        r = self.sim
        events = []
        for e in r.events:
            row = {str(k): v for k, v in e.details.items() if k not in ("t", "kind", "position")}
            events.append({"t": e.t, "kind": e.kind, "position": list(e.position), **row})
        return json_safe(
            {
                "scene": self.plan.scene.name,
                "route": list(self.plan.route),
                "objective": self.plan.objective,
                "planned": {
                    "length": self.plan.length,
                    "time": self.plan.time,
                    "drive_time": self.plan.drive_time,
                    **(
                        {"start_heading_deg": math.degrees(self.plan.start_heading)}
                        if self.plan.start_heading is not None
                        else {}
                    ),
                },
                "sim": {
                    **{k: v for k, v in r.summary().items() if k not in ("planned_time", "drive_time")},
                    "clean": r.clean,
                },
                "events": events,
                "rrd": str(self.recording) if self.recording is not None else None,
                **({"online": r.online.as_dict()} if r.online is not None else {}),
            }
        )

    def summary_lines(self) -> list[str]:
        """A short human summary of the task, one string per line."""
        p, r = self.plan, self.sim
        scene = p.scene
        diff = self.time_difference
        diff_text = f" ({100.0 * diff:+.2f} % vs drive time)" if math.isfinite(diff) else " (— vs drive time)"
        outcome = "goal reached" if r.reached_goal else f"stopped: {r.end_reason}"
        clearance = f"{r.min_clearance:.3f} u" if math.isfinite(r.min_clearance) else "n/a (no obstacles)"
        rtf = self.realtime_factor
        rtf_text = f"{rtf:.0f}x real time" if math.isfinite(rtf) else "faster than measurable"
        lines = [
            f"scene {scene.name}: {' -> '.join(p.route)} (objective: {p.objective})",
            f"  planned    length {p.length:10.4f} u   time {p.time:9.3f} s   drive time {p.drive_time:9.3f} s",
            f"  simulated  driven {r.distance:10.4f} u   time {r.time:9.3f} s{diff_text}, {outcome}",
            (
                f"  min clearance {clearance} (required {scene.clearance:g} u), "
                f"max tracking error {r.max_tracking_error:.4f} u"
            ),
            (
                f"  events: {plural(r.collisions, 'collision')}, {plural(r.rollovers, 'rollover')}, "
                f"{plural(r.overspeeds, 'overspeed')}, {plural(r.clearance_violations, 'clearance violation')}"
            ),
            (
                f"  wall time {r.wall_time:.2f} s for {r.steps} physics steps ({rtf_text}); "
                f"{self.wall_time:.2f} s in all"
            ),
            f"  recording: {self.recording}" if self.recording is not None else "  recording: off",
        ]
        if r.online is not None:
            lines.insert(5, online_line(r.online))
        if not r.reached_goal:
            lines.insert(3, f"  end: {r.end_detail}")
        return lines


def online_line(o: OnlineStats) -> str:
    """One summary line for a run on a changing floor: replans and their latency, stops, walkers."""
    ms = o.replan_ms
    latency = f" (p50 {ms['p50']:.0f} ms, max {ms['max']:.0f} ms)" if ms.get("p50") is not None else ""
    gap = f", closest to a mover {o.min_mover_gap:.3f} u" if math.isfinite(o.min_mover_gap) else ""
    blocked = ", BLOCKED" if o.blocked else ""
    return (
        f"  online: {plural(o.replans, 'replan')} of {plural(o.replan_attempts, 'planning')}{latency}, "
        f"{plural(o.stops, 'protective stop')}, mover contacts {o.mover_contacts} moving / "
        f"{o.contacts_at_rest} at rest{gap}{blocked}"
    )


def disturbance_text(disturbance: Disturbance | None) -> str | None:
    """How a run is disturbed, for its recording: the ``--disturb`` spec and the seed, or None."""
    if disturbance is None or not disturbance.active:
        return None
    return f"`{disturbance.spec()}`, seed {disturbance.seed}"


def _outcome(result: SimResult) -> tuple[bool, bool, float, str]:
    """(reached the goal, clean, t_end s, one line) of how a run ended, for its recording."""
    counts = [
        plural(n, word)
        for n, word in (
            (result.collisions, "collision"),
            (result.rollovers, "rollover"),
            (result.overspeeds, "overspeed"),
            (result.clearance_violations, "clearance violation"),
        )
        if n
    ]
    if result.end_reason == END_GOAL:
        head = "goal reached" + (f", not clean ({', '.join(counts)})" if counts else ", clean")
    else:
        head = f"{result.end_reason}: {result.end_detail}" + (f" ({', '.join(counts)})" if counts else "")
    return result.end_reason == END_GOAL, result.clean, float(result.time), head


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _abort_recorder(recorder: Any, err: BaseException) -> pathlib.Path | None:
    """Abort ``recorder`` after ``err``; the partial file's path (None if nothing is left)."""
    reason = "interrupted (Ctrl-C)" if isinstance(err, KeyboardInterrupt) else f"{type(err).__name__}: {err}"
    try:
        if recorder.closed_path is not None:
            return recorder.closed_path
        return recorder.abort(reason)
    except Exception:
        temp = pathlib.Path(recorder.temp_path)
        if not temp.exists():
            return None
        final = pathlib.Path(recorder.final_path)
        partial = final.with_name(final.name[: -len(".rrd")] + ".partial.rrd")
        try:
            os.replace(temp, partial)
        except OSError:
            return temp
        return partial


#: How rerun reports a failed write (its file writer runs in a thread and
#: surfaces the OS error as a RuntimeError on the next call or flush).
_WRITE_FAILURE = re.compile(r"os error \d+|failed to write|file-writer", re.IGNORECASE)


def _write_failure(err: BaseException) -> str | None:
    """The reason, in one line, when ``err`` is a failure to write the recording; else None."""
    if isinstance(err, OSError):
        return err.strerror or str(err) or type(err).__name__
    if isinstance(err, RuntimeError) and _WRITE_FAILURE.search(str(err)):
        return " ".join(str(err).split())
    return None


class _RecordingFailed(Exception):
    """A recorder call failed to write; ``reason`` says why, in one line."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class _GuardedRecorder:
    """The recorder as :func:`sim.run.simulate` sees it: a failure to write
    (full disk, file too large, I/O error) raised by any of its calls becomes
    :class:`_RecordingFailed`, told apart from errors of the simulation itself."""

    def __init__(self, recorder: Any) -> None:
        self._recorder = recorder

    def _call(self, name: str, *args: Any) -> Any:
        try:
            return getattr(self._recorder, name)(*args)
        except Exception as err:
            reason = _write_failure(err)
            if reason is None:
                raise
            raise _RecordingFailed(reason) from err

    def log_static(self, *args: Any) -> None:
        self._call("log_static", *args)

    def log_steps(self, chunk: Any) -> None:
        self._call("log_steps", chunk)

    def log_event(self, event: Any) -> None:
        self._call("log_event", event)

    def describe(self, **what: Any) -> None:
        try:
            self._recorder.describe(**what)
        except Exception as err:
            reason = _write_failure(err)
            if reason is None:
                raise
            raise _RecordingFailed(reason) from err

    def log_outcome(self, *args: Any) -> None:
        self._call("log_outcome", *args)

    def log_online(self, result: Any) -> None:
        self._call("log_online", result)

    def finish(self) -> pathlib.Path:
        return self._call("finish")


def simulate_plan(
    plan: PlanResult,
    *,
    rrd_path: str | os.PathLike | None = None,
    progress: Callable[[float], None] | None = None,
    sim_params: SimParams = SimParams(),
    robot: RobotParams | None = None,
    pursuit: PursuitParams = PursuitParams(),
    recording_params: Any = None,
    disturbance: Disturbance | None = None,
) -> TaskResult:
    """Simulate a plan already made, recording it to ``rrd_path`` if given.

    Parameters
    ----------
    plan : from :meth:`planner.plan.Planner.plan`
    rrd_path : where the ``.rrd`` goes (checked with :func:`check_recording_path`
        first), or None for no recording
    progress : optional ``callable(fraction)`` (0..1 of the path driven)
    sim_params, robot, pursuit : passed to :func:`sim.run.simulate`
    recording_params : optional :class:`sim.recording.RecordingParams`
    disturbance : optional :class:`sim.disturb.Disturbance` (seeded slip, pushes, pose noise)

    Raises
    ------
    RecordingPathError : ``rrd_path`` is not writable or its disk has not the
        room the recording may need (before simulating); or writing failed
        during the run (the disk filled up): one line naming what was kept
    BaseException : anything raised while simulating, after the recording was
        aborted; its ``partial_recording`` attribute names the partial file
    """
    wall0 = _time.perf_counter()
    check_robot_fits(plan.scene, robot=robot)  # before any recording is opened
    check_followable(plan.path, plan.scene, robot, sim_params)  # a kink, a run that would not end: exit 2
    recorder = guarded = None
    if rrd_path is not None:
        rrd_path = check_recording_path(rrd_path, recording_budget(plan, sim_params))
        from arcpath.sim.recording import RunRecorder  # rerun loads only when recording

        name = f"{plan.scene.name}: {' -> '.join(plan.route)} ({plan.objective})"
        try:
            recorder = RunRecorder(rrd_path, recording_name=name, params=recording_params)
        except Exception as err:
            reason = _write_failure(err)
            if reason is None:
                raise
            raise RecordingPathError(f"{rrd_path}: cannot write the recording ({reason})") from None
        guarded = _GuardedRecorder(recorder)
    try:
        if guarded is not None:
            guarded.describe(
                route=list(zip(plan.route, plan.points)),
                objective=plan.objective,
                disturbance=disturbance_text(disturbance),
            )
        result = simulate(
            plan.scene,
            plan.path,
            robot=robot,
            sim=sim_params,
            pursuit=pursuit,
            recorder=guarded,
            progress=progress,
            disturbance=disturbance,
            waypoints=plan.points[1:-1],
        )
        if guarded is not None:
            if result.online is not None:  # a floor that changed: movers, scans, replans
                guarded.log_online(result)
            guarded.log_outcome(*_outcome(result))
        final = guarded.finish() if guarded is not None else None
    except BaseException as err:
        partial = _abort_recorder(recorder, err) if recorder is not None else None
        if isinstance(err, _RecordingFailed):
            kept = f"; what was written is kept in {partial}" if partial is not None else ""
            raise RecordingPathError(f"{rrd_path}: writing the recording failed ({err.reason}){kept}") from None
        if partial is not None:
            err.partial_recording = partial  # type: ignore[attr-defined]
            err.add_note(f"partial recording kept at {partial}")
        raise
    return TaskResult(plan=plan, sim=result, recording=final, wall_time=_time.perf_counter() - wall0)


def run_task(
    scene: Scene,
    labels: Sequence[str],
    points: Sequence[Point],
    objective: str = "length",
    *,
    rrd_path: str | os.PathLike | None = None,
    progress: Callable[[float], None] | None = None,
    sim_params: SimParams = SimParams(),
    robot: RobotParams | None = None,
    pursuit: PursuitParams = PursuitParams(),
    planner: Planner | None = None,
    recording_params: Any = None,
    disturbance: Disturbance | None = None,
    on_plan: Callable[[PlanResult], None] | None = None,
    start_heading: float | None = None,
) -> TaskResult:
    """Plan ``points`` (u, in order, named ``labels``) on ``scene`` for
    ``objective``, then :func:`simulate_plan` it. ``on_plan(plan)`` is called
    in between (the CLI announces a long run there).

    ``rrd_path`` is checked before planning, so an unwritable recording (or a
    full disk) fails before any work; once planned, the room the recording may
    need is checked again before simulating. ``planner`` reuses a :class:`Planner` (and its tangent
    graphs) across tasks on the same scene. ``start_heading`` (rad) plans
    from that pose (:func:`arcpath.plan`); the robot starts facing it.

    Raises
    ------
    RecordingPathError, RouteError, NoPathError, UnsupportedError, PathCheckError
        (exit codes 2, 2, 3, 2, 1), and whatever :func:`simulate_plan` raises
    """
    wall0 = _time.perf_counter()
    if rrd_path is not None:
        rrd_path = check_recording_path(rrd_path, _RECORDING_BASE_BYTES)
    if planner is None:
        planner = Planner(scene)
    elif planner.scene is not scene:
        raise ValueError("run_task: the planner was made for another scene")
    plan = planner.plan(points, labels=labels, objective=objective, start_heading=start_heading)
    if on_plan is not None:
        on_plan(plan)
    task = simulate_plan(
        plan,
        rrd_path=rrd_path,
        progress=progress,
        sim_params=sim_params,
        robot=robot,
        pursuit=pursuit,
        recording_params=recording_params,
        disturbance=disturbance,
    )
    return TaskResult(plan=task.plan, sim=task.sim, recording=task.recording, wall_time=_time.perf_counter() - wall0)
