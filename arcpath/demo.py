"""The demo: plan and simulate the seed paper's five tasks, write the results.

:func:`run_demo` runs the seed paper's task list (``scenes/cumcm2012.tasks.toml``:
O→A, O→B, O→C, the tour O→A→B→C→O, and the fastest O→A) on a scene with one shared
:class:`~planner.plan.Planner`, and writes into a logs directory

* one ``.rrd`` recording and one PNG figure (:func:`sim.plot.plot_run`) per task,
* ``results.md``: the results table (markdown) with the paper's figures beside ours,
* ``results.json``: the same rows as strict JSON, with the run's date, the
  machine, and its status (``"completed"``, ``"interrupted"`` or ``"failed"``).

The logs directory is checked (and created) before any work. Each task's
files are named ``<scene>-<route>-<objective>.{rrd,png}``; a task's files
from an earlier demo are removed when that task starts, so the directory
never mixes two runs' outputs for one task.

On Ctrl-C (or any other exception) the finished tasks' files stay as they
are, the running task's recording is closed under a ``.partial.rrd`` name
(:func:`arcpath.session.run_task` does that), ``results.json`` and
``results.md`` are written with what was done, and the exception is raised
again carrying the :class:`DemoReport` in its ``demo_report`` attribute.

Units: lengths u, times s.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import pathlib
import platform
import time as _time
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from arcpath.controllers.params import PursuitParams
from arcpath.files import nearest_existing, unwritable_reason
from arcpath.planner.errors import InputFileError, RouteError
from arcpath.planner.plan import OBJECTIVES, Planner
from arcpath.planner.scene import Scene
from arcpath.session import RecordingPathError, TaskResult, json_safe, run_task
from arcpath.sim.params import RobotParams, SimParams

__all__ = [
    "RESULTS_JSON",
    "RESULTS_MD",
    "STATUS_COMPLETED",
    "STATUS_FAILED",
    "STATUS_INTERRUPTED",
    "SUMMARY_WIDTH",
    "DemoReport",
    "DemoRow",
    "DemoTask",
    "TaskFileError",
    "TaskList",
    "check_logs_dir",
    "load_tasks",
    "run_demo",
    "run_fleet_demo",
]

#: Largest task list file accepted (characters).
_MAX_TASK_FILE_CHARS = 1_000_000

#: File names of the results, inside the logs directory.
RESULTS_MD = "results.md"
RESULTS_JSON = "results.json"

STATUS_COMPLETED = "completed"
STATUS_INTERRUPTED = "interrupted"
STATUS_FAILED = "failed"


class TaskFileError(InputFileError):
    """A task list file that cannot be used: ``source: field: detail`` (exit code 2)."""


@dataclass(frozen=True, slots=True)
class DemoTask:
    """One task of the demo.

    Attributes
    ----------
    name : shown in the table, e.g. ``"O→A"``
    route : scene point names, in order
    objective : ``"length"`` or ``"time"``
    paper_length : u, the seed paper's length for this task, or None where it gives none
    """

    name: str
    route: tuple[str, ...]
    objective: str = "length"
    paper_length: float | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("DemoTask.name must not be empty")
        if len(self.route) < 2:
            raise ValueError(f"DemoTask {self.name}: a route needs at least two points, got {self.route!r}")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"DemoTask {self.name}: objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.paper_length is not None and not (math.isfinite(self.paper_length) and self.paper_length > 0):
            raise ValueError(f"DemoTask {self.name}: paper_length must be finite and > 0, got {self.paper_length}")

    def stem(self, scene_name: str) -> str:
        """File stem of the task's recording and figure: ``<scene>-<route>-<objective>``."""
        from arcpath.sim.recording import sanitize_name

        return "-".join((sanitize_name(scene_name), sanitize_name("".join(self.route)), sanitize_name(self.objective)))


#: Keys of a task list file and of each of its ``[[task]]`` tables.
_TASK_FILE_KEYS = ("scene", "task")
_TASK_KEYS = ("name", "route", "objective", "paper_length")


@dataclass(frozen=True, slots=True)
class TaskList:
    """The tasks of a task list file and the scene their paper figures belong to.

    Attributes
    ----------
    scene_name : the ``name`` of the scene whose figures ``paper_length`` gives
    tasks : in the order the demo runs them
    """

    scene_name: str
    tasks: tuple[DemoTask, ...]


def load_tasks(path: str | os.PathLike | None = None) -> TaskList:
    """Read a task list (TOML: ``scene`` and ``[[task]]`` tables); default: the seed paper's.

    Raises
    ------
    TaskFileError : one line naming the file, the field and the problem (exit code 2)
    """
    from arcpath.planner.scene_io import read_input_text
    from arcpath.scenes import bundled_tasks_path

    source = os.fspath(bundled_tasks_path() if path is None else path)
    text = read_input_text(source, _MAX_TASK_FILE_CHARS, TaskFileError, "task file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise TaskFileError(source, "", f"invalid TOML: {err}") from None
    unknown = sorted(set(data) - set(_TASK_FILE_KEYS))
    if unknown:
        raise TaskFileError(source, unknown[0], f"unknown field (expected one of {', '.join(_TASK_FILE_KEYS)})")
    scene_name = data.get("scene", "")
    if not isinstance(scene_name, str):
        raise TaskFileError(source, "scene", f"expected a scene name, got {scene_name!r}")
    tables = data.get("task", [])
    if not isinstance(tables, list) or not tables:
        raise TaskFileError(source, "task", "expected one or more [[task]] tables")
    tasks = []
    for k, table in enumerate(tables, 1):
        where = f"task[{k}]"
        unknown = sorted(set(table) - set(_TASK_KEYS))
        if unknown:
            raise TaskFileError(
                source, f"{where}.{unknown[0]}", f"unknown field (expected one of {', '.join(_TASK_KEYS)})"
            )
        route = table.get("route")
        if not isinstance(route, list) or not all(isinstance(p, str) for p in route):
            raise TaskFileError(source, f"{where}.route", f"expected a list of point names, got {route!r}")
        paper = table.get("paper_length")
        if paper is not None and (isinstance(paper, bool) or not isinstance(paper, (int, float))):
            raise TaskFileError(source, f"{where}.paper_length", f"expected a number, got {paper!r}")
        try:
            tasks.append(
                DemoTask(
                    str(table.get("name", "")),
                    tuple(route),
                    table.get("objective", "length"),
                    None if paper is None else float(paper),
                )
            )
        except ValueError as err:
            raise TaskFileError(source, where, str(err)) from None
    return TaskList(scene_name, tuple(tasks))


#: The row's fields that are the run's own figures, as :meth:`SimResult.summary` names them.
_RUN_FIGURES = (
    "min_clearance",
    "max_tracking_error",
    "collisions",
    "rollovers",
    "overspeeds",
    "clearance_violations",
    "reached_goal",
)


@dataclass(frozen=True, slots=True)
class DemoRow:
    """One finished task: what the table and ``results.json`` show.

    Attributes
    ----------
    task, route, objective : from the :class:`DemoTask`
    planned_length : u
    paper_length : u, the paper's figure, or None
    planned_time : s, at the speed law with instant speed changes (the paper's model)
    drive_time : s, the plan's time for the scene's robot, from rest to rest
        at its wheels' speed and acceleration
    sim_time : s, simulated time to the goal (or to the stop)
    time_difference : (sim_time - drive_time) / drive_time, dimensionless; nan
        when the run did not reach the goal
    min_clearance : u, least clearance over the run
    max_tracking_error : u, largest cross-track error
    collisions, rollovers, overspeeds, clearance_violations : event counts
    reached_goal, clean : the run's outcome
    failure : why the run is not clean, or None
    rrd, png : file names inside the logs directory
    wall_time : s of wall time for the task (plan, simulation, recording, figure)
    """

    task: str
    route: tuple[str, ...]
    objective: str
    planned_length: float
    paper_length: float | None
    planned_time: float
    drive_time: float
    sim_time: float
    time_difference: float
    min_clearance: float
    max_tracking_error: float
    collisions: int
    rollovers: int
    overspeeds: int
    clearance_violations: int
    reached_goal: bool
    clean: bool
    failure: str | None
    rrd: str
    png: str
    wall_time: float

    @classmethod
    def from_task(
        cls, task: DemoTask, result: TaskResult, *, paper_length: float | None, rrd: str, png: str, wall_time: float
    ) -> DemoRow:
        figures = result.sim.summary()
        return cls(
            task=task.name,
            route=task.route,
            objective=task.objective,
            planned_length=result.plan.length,
            paper_length=paper_length,
            planned_time=result.plan.time,
            drive_time=result.plan.drive_time,
            sim_time=result.sim.time,
            time_difference=result.time_difference,
            **{name: figures[name] for name in _RUN_FIGURES},
            clean=result.clean,
            failure=result.failure_reason(),
            rrd=rrd,
            png=png,
            wall_time=wall_time,
        )

    def to_json(self) -> dict[str, Any]:
        """The row as strict-JSON-ready types (non-finite floats become None)."""
        return json_safe({name: getattr(self, name) for name in self.__slots__})


def _num(value: float | None, digits: int) -> str:
    if value is None:
        return ""
    return f"{value:.{digits}f}" if math.isfinite(value) else "n/a"


def _percent(value: float) -> str:
    return f"{100.0 * value:+.2f} %" if math.isfinite(value) else "—"


#: Markdown table columns: header and how a row shows in it.
_COLUMNS: tuple[tuple[str, Callable[[DemoRow], str]], ...] = (
    ("task", lambda r: r.task),
    ("objective", lambda r: r.objective),
    ("planned length (u)", lambda r: _num(r.planned_length, 4)),
    ("paper length (u)", lambda r: _num(r.paper_length, 4)),
    ("planned time (s)", lambda r: _num(r.planned_time, 3)),
    ("drive time (s)", lambda r: _num(r.drive_time, 3)),
    ("sim time (s)", lambda r: _num(r.sim_time, 3)),
    ("sim vs drive time", lambda r: _percent(r.time_difference)),
    ("min clearance (u)", lambda r: _num(r.min_clearance, 3)),
    ("max tracking error (u)", lambda r: _num(r.max_tracking_error, 4)),
    ("collisions", lambda r: str(r.collisions)),
    ("rollovers", lambda r: str(r.rollovers)),
    ("clean", lambda r: "yes" if r.clean else "**no**"),
    ("recording", lambda r: f"`{r.rrd}`"),
    ("figure", lambda r: f"`{r.png}`"),
)


#: Widest line (characters) of :meth:`DemoReport.summary_table`.
SUMMARY_WIDTH = 100

#: The terminal summary's columns: header, width, cell.
_SUMMARY_COLUMNS: tuple[tuple[str, int, Callable[[DemoRow], str]], ...] = (
    ("task", 14, lambda r: r.task),
    ("objective", 10, lambda r: r.objective),
    ("length (u)", 10, lambda r: _num(r.planned_length, 4)),
    ("time (s)", 9, lambda r: _num(r.planned_time, 3)),
    ("drive (s)", 9, lambda r: _num(r.drive_time, 3)),
    ("sim (s)", 9, lambda r: _num(r.sim_time, 3)),
    ("sim vs drive", 12, lambda r: _percent(r.time_difference)),
    ("clean", 5, lambda r: "yes" if r.clean else "NO"),
)


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|")


@dataclass(frozen=True, slots=True)
class DemoReport:
    """What a demo run did.

    Attributes
    ----------
    scene : scene name
    logs_dir : the directory written to
    tasks : names of every task the run was to do, in order
    rows : one per finished task, in order
    status : ``"completed"``, ``"interrupted"`` (Ctrl-C) or ``"failed"`` (another exception)
    started, finished : ISO 8601 UTC times
    wall_time : s of wall time for the whole run
    machine : platform, Python and library versions
    stopped_task : name of the task running when the run stopped (None if it
        stopped between tasks or completed)
    partial_recording : file name of the stopped task's partial ``.rrd``, or None
    stopped_recording : file name of the stopped task's finished ``.rrd`` (the
        run stopped after the simulation, while drawing the figure), or None
    error : one line naming the exception of a failed run, or None
    """

    scene: str
    logs_dir: pathlib.Path
    tasks: tuple[str, ...]
    rows: tuple[DemoRow, ...]
    status: str
    started: str
    finished: str
    wall_time: float
    machine: dict[str, Any] = field(compare=False)
    stopped_task: str | None = None
    partial_recording: str | None = None
    stopped_recording: str | None = None
    error: str | None = None

    @property
    def completed(self) -> bool:
        return self.status == STATUS_COMPLETED

    @property
    def not_clean(self) -> tuple[DemoRow, ...]:
        """The finished rows whose run is not clean."""
        return tuple(r for r in self.rows if not r.clean)

    @property
    def clean(self) -> bool:
        """Every task finished, and every run clean."""
        return self.completed and not self.not_clean

    @property
    def results_md(self) -> pathlib.Path:
        return self.logs_dir / RESULTS_MD

    @property
    def results_json(self) -> pathlib.Path:
        return self.logs_dir / RESULTS_JSON

    def to_json(self) -> dict[str, Any]:
        """``results.json``'s object (strict JSON: no inf/nan)."""
        stopped = None
        if not self.completed:
            stopped = {
                "task": self.stopped_task,
                "partial_recording": self.partial_recording,
                "finished_recording": self.stopped_recording,
                "error": self.error,
            }
        return json_safe(
            {
                "status": self.status,
                "scene": self.scene,
                "started": self.started,
                "finished": self.finished,
                "wall_time": self.wall_time,
                "machine": self.machine,
                "logs_dir": str(self.logs_dir),
                "tasks": list(self.tasks),
                "finished_tasks": len(self.rows),
                "clean": self.clean,
                "not_clean": [r.task for r in self.not_clean],
                "interrupted": stopped if self.status == STATUS_INTERRUPTED else None,
                "failed": stopped if self.status == STATUS_FAILED else None,
                "rows": [r.to_json() for r in self.rows],
            }
        )

    def markdown_table(self) -> str:
        """The results table in markdown, one row per finished task."""
        lines = [
            "| " + " | ".join(h for h, _ in _COLUMNS) + " |",
            "|"
            + "|".join(
                "---" if h in ("task", "objective", "clean", "recording", "figure") else "---:" for h, _ in _COLUMNS
            )
            + "|",
        ]
        for row in self.rows:
            lines.append("| " + " | ".join(_md_cell(show(row)) for _, show in _COLUMNS) + " |")
        return "\n".join(lines)

    def summary_table(self) -> str:
        """The results for a terminal: a plain table of the key columns, at most
        :data:`SUMMARY_WIDTH` characters wide (the full table is ``results.md``)."""
        cols = [(h, w, show) for h, w, show in _SUMMARY_COLUMNS]
        lines = ["  ".join(f"{h:<{w}}" if i < 2 else f"{h:>{w}}" for i, (h, w, _) in enumerate(cols)).rstrip()]
        for row in self.rows:
            cells = [show(row) for _, _, show in cols]
            lines.append(
                "  ".join(
                    f"{c:<{w}}" if i < 2 else f"{c:>{w}}" for i, (c, (_, w, _)) in enumerate(zip(cells, cols))
                ).rstrip()
            )
        return "\n".join(lines)

    def status_line(self) -> str:
        """One line: how far the run got."""
        done = f"{len(self.rows)} of {len(self.tasks)} tasks finished"
        if self.status == STATUS_COMPLETED:
            bad = self.not_clean
            verdict = "all runs clean" if not bad else "not clean: " + ", ".join(r.task for r in bad)
            return f"completed: {done}, {verdict}"
        where = f" during {self.stopped_task}" if self.stopped_task else " between tasks"
        partial = f"; partial recording {self.partial_recording}" if self.partial_recording else ""
        if self.stopped_recording:
            partial += f"; its recording {self.stopped_recording} is complete, its figure is not drawn"
        why = f" ({self.error})" if self.error else ""
        return f"{self.status}{where}{why}: {done}{partial}"

    def markdown(self) -> str:
        """``results.md``: a heading, the run's circumstances, the table and notes."""
        m = self.machine
        out = [
            f"# arcpath demo: the seed tasks on {self.scene}",
            "",
            f"- status: {self.status_line()}",
            f"- run: {self.started} to {self.finished} (UTC), {self.wall_time:.1f} s wall time",
            f"- machine: {m.get('platform', '?')}, {m.get('cpus', '?')} CPUs, Python {m.get('python', '?')}",
            "",
            self.markdown_table(),
            "",
            "Notes:",
            "",
            "- *paper length*: the seed paper's figure for the task, blank where it gives none.",
            (
                "- *planned time*: the path at the speed law with instant speed changes (the paper's model); "
                "*drive time*: the plan's time for the scene's robot, from rest to rest at its wheels' speed and "
                "acceleration; *sim time*: the simulated robot's time to the goal; *sim vs drive time*: "
                "(sim - drive) / drive, — for a run that stopped."
            ),
            "- *clean*: goal reached with no collision, rollover, overspeed or clearance violation.",
            f"- files are in `{self.logs_dir}`; open a recording with `arcpath replay <file>.rrd`.",
        ]
        for row in self.not_clean:
            out.append(f"- {row.task}: {row.failure}")
        return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- files


def check_logs_dir(logs_dir: str | os.PathLike) -> pathlib.Path:
    """Check that the demo can write into ``logs_dir``, create it, and return it.

    A missing directory is created (with its parents) once the nearest
    existing ancestor is known to be a writable directory: a temporary file
    is made and removed there, which also catches read-only file systems.
    Existing result files must be writable.

    Raises
    ------
    RecordingPathError : one line naming the directory and the problem (exit 2)
    """
    path = pathlib.Path(logs_dir)
    if path.exists() and not path.is_dir():
        raise RecordingPathError(f"{path}: logs directory is not a directory")
    existing = nearest_existing(path)
    if not existing.is_dir():
        raise RecordingPathError(f"{path}: cannot create the logs directory: {existing} is not a directory")
    reason = unwritable_reason(existing)
    if reason is not None:
        what = "logs directory is not writable" if existing == path else f"cannot create it: {existing} is not writable"
        raise RecordingPathError(f"{path}: {what} ({reason})")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise RecordingPathError(f"{path}: cannot create the logs directory ({err.strerror or err})") from None
    for name in (RESULTS_MD, RESULTS_JSON):
        target = path / name
        if target.is_dir() or (target.exists() and not os.access(target, os.W_OK)):
            raise RecordingPathError(f"{target}: cannot write the results there")
    return path


def _write_atomic(path: pathlib.Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file: never a half-written file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")  # open() keeps the umask's permissions
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_results(report: DemoReport) -> None:
    _write_atomic(
        report.results_json, json.dumps(report.to_json(), allow_nan=False, indent=2, ensure_ascii=False) + "\n"
    )
    _write_atomic(report.results_md, report.markdown())


def _machine() -> dict[str, Any]:
    """Where the demo ran: platform, CPUs, Python and the main libraries' versions."""
    from importlib import metadata

    versions: dict[str, str | None] = {}
    for dist in ("arcpath", "numpy", "scipy", "shapely", "pymunk", "rerun-sdk", "matplotlib"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return {
        "node": platform.node(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "versions": versions,
    }


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _remove_stale(*paths: pathlib.Path) -> None:
    for p in paths:
        p.unlink(missing_ok=True)


# --------------------------------------------------------------------------- the run


def run_demo(
    scene: Scene,
    logs_dir: str | os.PathLike,
    *,
    progress: Callable[[str, float], None] | None = None,
    tasks: TaskList | Sequence[DemoTask] | None = None,
    sim_params: SimParams = SimParams(),
    robot: RobotParams | None = None,
    pursuit: PursuitParams = PursuitParams(),
) -> DemoReport:
    """Plan, simulate, record and draw each task; write ``results.md`` and ``results.json``.

    Parameters
    ----------
    scene : the world (the paper's figures are shown only on the scene the task list names)
    logs_dir : where every file goes (checked and created before any work)
    progress : optional ``callable(label, fraction)``: ``label`` names the
        task like ``"[3/5] O→C"``, ``fraction`` (0..1) is how much of it is
        driven; called with 0 when a task starts and 1 when it is done
    tasks : a :class:`TaskList`, or tasks whose paper figures belong to the seed
        scene; default: the seed paper's (:func:`load_tasks`)
    sim_params, robot, pursuit : passed to :func:`arcpath.session.run_task`

    Returns
    -------
    DemoReport : status ``"completed"``; runs that are not clean are rows
        with ``clean`` False (see :attr:`DemoReport.not_clean`)

    Raises
    ------
    RecordingPathError : ``logs_dir`` cannot be written (before any work)
    RouteError : a task names a point the scene does not have (before any work)
    BaseException : whatever stopped the run (KeyboardInterrupt on Ctrl-C),
        after the results were written; its ``demo_report`` attribute holds
        the :class:`DemoReport` (status ``"interrupted"`` or ``"failed"``)
    """
    wall0 = _time.perf_counter()
    started = _now()
    logs = check_logs_dir(logs_dir)
    if not isinstance(tasks, TaskList):
        seed = load_tasks()
        tasks = seed if tasks is None else TaskList(seed.scene_name, tuple(tasks))
    paper_scene, tasks = tasks.scene_name, tasks.tasks
    if not tasks:
        raise ValueError("run_demo: no tasks")
    stems = [t.stem(scene.name) for t in tasks]
    if len(set(stems)) != len(stems):
        raise ValueError("run_demo: two tasks share a route and an objective (their files would collide)")
    points = []
    for t in tasks:
        try:
            points.append([scene.point(name) for name in t.route])
        except KeyError as err:
            raise RouteError(f"demo task {t.name}: {err.args[0]}") from None
    machine = _machine()
    planner = Planner(scene)
    rows: list[DemoRow] = []
    current: DemoTask | None = None
    current_rrd: pathlib.Path | None = None  # the running task's finished recording

    def report(status: str, **extra: Any) -> DemoReport:
        return DemoReport(
            scene=scene.name,
            logs_dir=logs,
            tasks=tuple(t.name for t in tasks),
            rows=tuple(rows),
            status=status,
            started=started,
            finished=_now(),
            wall_time=_time.perf_counter() - wall0,
            machine=machine,
            **extra,
        )

    try:
        for i, (task, stem, pts) in enumerate(zip(tasks, stems, points)):
            current, current_rrd = task, None
            label = f"[{i + 1}/{len(tasks)}] {task.name}"
            rrd, png = logs / f"{stem}.rrd", logs / f"{stem}.png"
            _remove_stale(rrd, logs / f"{stem}.partial.rrd", png)
            task_wall0 = _time.perf_counter()
            if progress is not None:
                progress(label, 0.0)
            on_progress = (lambda f, _label=label: progress(_label, f)) if progress is not None else None
            result = run_task(
                scene,
                task.route,
                pts,
                task.objective,
                rrd_path=rrd,
                progress=on_progress,
                sim_params=sim_params,
                robot=robot,
                pursuit=pursuit,
                planner=planner,
            )
            current_rrd = result.recording
            from arcpath.sim.plot import plot_run  # matplotlib loads only now

            plot_run(scene, result.plan.path, result.sim, png, title=_figure_title(scene, task, result))
            paper = task.paper_length if scene.name == paper_scene else None
            rows.append(
                DemoRow.from_task(
                    task,
                    result,
                    paper_length=paper,
                    rrd=rrd.name,
                    png=png.name,
                    wall_time=_time.perf_counter() - task_wall0,
                )
            )
            current, current_rrd = None, None
            if progress is not None:
                progress(label, 1.0)
    except BaseException as err:
        partial = getattr(err, "partial_recording", None)
        interrupted = isinstance(err, KeyboardInterrupt)
        stopped = report(
            STATUS_INTERRUPTED if interrupted else STATUS_FAILED,
            stopped_task=current.name if current is not None else None,
            partial_recording=pathlib.Path(partial).name if partial is not None else None,
            stopped_recording=current_rrd.name if current_rrd is not None else None,
            error=None if interrupted else f"{type(err).__name__}: {err}",
        )
        try:
            _write_results(stopped)
        except OSError as write_err:
            err.add_note(f"could not write the demo results: {write_err}")
        err.demo_report = stopped  # type: ignore[attr-defined]
        raise
    done = report(STATUS_COMPLETED)
    _write_results(done)
    return done


def _figure_title(scene: Scene, task: DemoTask, result: TaskResult) -> str:
    r = result.sim
    outcome = "clean" if result.clean else ("goal reached, not clean" if r.reached_goal else r.end_reason)
    return (
        f"{scene.name}: {task.name} (objective {task.objective}): planned {result.plan.length:.4f} u, "
        f"{result.plan.time:.3f} s; simulated {r.time:.3f} s ({_percent(result.time_difference)}), {outcome}"
    )


def run_fleet_demo(
    logs_dir: str | os.PathLike,
    *,
    delay: tuple[str, float, float] | None = None,
    fleet_file: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """The fleet task: the bundled 8-robot seed-floor fleet (``scenes/cumcm2012.fleet.toml``)
    planned and driven in one world; writes ``fleet-cumcm2012.{rrd,png,json}`` into ``logs_dir``
    and returns the JSON object (:func:`arcpath.fleet.fleet_json`, plus ``"clean"``).

    ``delay``: ``(robot, t, d)`` holds one robot still for ``d`` s from ``t`` s;
    ``fleet_file`` replaces the bundled fleet (the files keep their names).
    """
    from arcpath.fleet import fleet_json, run_fleet
    from arcpath.planner.fleet import plan_fleet
    from arcpath.planner.fleet_io import load_fleet
    from arcpath.scenes import bundled_fleet_path
    from arcpath.sim.fleet import Delay
    from arcpath.sim.fleet_plot import plot_fleet

    logs = check_logs_dir(logs_dir)
    stem = "fleet-cumcm2012"
    rrd, png, out = logs / f"{stem}.rrd", logs / f"{stem}.png", logs / f"{stem}.json"
    _remove_stale(rrd, logs / f"{stem}.partial.rrd", png, out)
    fleet = load_fleet(bundled_fleet_path() if fleet_file is None else fleet_file)
    plan = plan_fleet(fleet.scene, fleet.robots, fleet.separation)
    run = run_fleet(plan, delays=[Delay(*delay)] if delay else (), rrd=rrd)
    plot_fleet(plan, run.sim, png)
    data = fleet_json(plan, run.sim, run.recording)
    data["clean"] = run.failure_reason() is None
    _write_atomic(out, json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n")
    return data
