"""Faults while simulating and recording, with nothing lost.

* A physics blow-up (a NaN or an extreme impulse injected into the body) is
  caught at the step it happens, reported as a fault event, and the
  recording so far is finished and readable.
* A robot that cannot follow its path ends with a clear reason, in bounded time.
* Ctrl-C (a real SIGINT, end to end) during ``arcpath simulate`` and
  ``arcpath demo``: exit 130 after little work (CPU time after the signal,
  not wall time, is bounded; see STOP_CPU_S); finished recordings intact, the
  interrupted one closed under a ``.partial.rrd`` name.
* A full disk is refused before any work; a write failure during the run is
  one line (exit 2), no traceback, and what was written is kept.
* Recording names come from scene names only after sanitising: a scene named
  ``../../etc/passwd`` records inside ``logs/``.

Runs that ``sim/`` already tests (time limit, stall, tracking fault) are in
tests/test_sim.py; this file adds what happens around them.
"""

from __future__ import annotations

import errno
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from arcpath.planner.errors import EXIT_INPUT, EXIT_RUN_NOT_CLEAN
from arcpath.planner.plan import Planner
from arcpath.session import RECORDING_BYTES_PER_STEP, recording_budget, run_task
from arcpath.sim.params import SimParams
from arcpath.sim.recording import RunRecorder, read_recording
from arcpath.sim.types import END_INVALID, END_STALLED
from arcpath.sim.world import World

from .common import REPO, SEED_SCENE, run_arcpath, seed_scene

ARCPATH = pathlib.Path(sys.executable).with_name("arcpath")
SHORT = ["--route", "O", "30,20"]
#: The step (1-based) at which a fault is injected: not a control step (those
#: come every 4 physics steps) and not a batch boundary.
AT_STEP = 501


def _command(*argv: str) -> list[str]:
    """``arcpath ARGV...``: the installed console script, else ``python -m arcpath``."""
    base = [str(ARCPATH)] if ARCPATH.exists() else [sys.executable, "-m", "arcpath"]
    return [*base, *argv]


# --------------------------------------------------------------------------- physics blow-ups


def _inject(monkeypatch, kind: str, at: int = AT_STEP) -> None:
    """After physics step ``at`` corrupt the robot body: the fault-injection
    point is :meth:`sim.world.World.step`, wrapped here for the test only."""
    original = World.step

    def step(self, dt):
        original(self, dt)
        self._fault_steps = getattr(self, "_fault_steps", 0) + 1
        if self._fault_steps == at:
            if kind == "nan velocity":
                self.body.velocity = (math.nan, math.nan)
            elif kind == "nan position":
                self.body.position = (math.nan, self.body.position.y)
            elif kind == "impulse":  # 1e9 impulse on a 10-mass body: 1e8 u/s
                self.body.apply_impulse_at_local_point((1e9, 0.0))

    monkeypatch.setattr(World, "step", step)


@pytest.mark.parametrize("kind", ["nan velocity", "nan position", "impulse"])
def test_a_blow_up_is_caught_at_its_step_and_the_recording_is_kept(tmp_path, monkeypatch, kind):
    _inject(monkeypatch, kind)
    scene = seed_scene()
    final = tmp_path / "run.rrd"
    task = run_task(scene, ["O", "A"], [scene.point("O"), scene.point("A")], rrd_path=final)
    r, dt = task.sim, SimParams().dt
    assert r.end_reason == END_INVALID and not r.reached_goal and not r.clean
    assert r.time == pytest.approx(AT_STEP * dt, abs=1e-9)  # the very step of the blow-up
    assert r.steps == AT_STEP  # every step before it is in the trace
    fault = r.events[-1]
    assert fault.kind == "fault" and fault.t == r.time and fault.details["reason"] == END_INVALID
    assert all(math.isfinite(v) for v in fault.position)
    assert "invalid state" in task.failure_reason()
    # The recording is finished (not partial), readable, and holds every sane step and the fault.
    assert task.recording == final and sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    rec = read_recording(final)
    drawn = rec.rows["/world/robot"]
    assert drawn == (AT_STEP - 1 if kind == "nan position" else AT_STEP)
    t, _ = rec.positions()
    assert t.max() <= r.time + 1e-9
    assert any(row.text.startswith("fault at t=") and "invalid state" in row.text for row in rec.texts("events"))
    assert json.dumps(task.to_json(), allow_nan=False)  # strict JSON even with NaN in the trace


def test_a_blow_up_in_the_cli_is_a_not_clean_run_with_one_reason(tmp_path, monkeypatch):
    _inject(monkeypatch, "nan velocity")
    rc, out, err = run_arcpath(["simulate", *SHORT, "--json", "--rrd", str(tmp_path / "x.rrd")])
    assert rc == EXIT_RUN_NOT_CLEAN
    assert json.loads(out)["sim"]["end_reason"] == END_INVALID
    assert err.count("\n") == 1 and err.startswith("arcpath simulate: run not clean: invalid state: ")
    assert read_recording(tmp_path / "x.rrd").rows["/world/robot"] == AT_STEP


def test_a_robot_that_cannot_follow_ends_in_bounded_time_with_a_reason(tmp_path):
    scene = seed_scene()
    points = [scene.point("O"), (30.0, 20.0)]
    # Wheels that give a fifth of every command (speed_scale 0.2): it falls behind its plan. (Weak
    # traction no longer does: the drive time plans with the drive force, issue 22.)
    sim = SimParams(speed_scale=0.2)
    task = run_task(scene, ["O", "30,20"], points, rrd_path=tmp_path / "slow.rrd", sim_params=sim)
    r = task.sim
    limit = sim.time_limit_factor * task.plan.drive_time + sim.time_limit_slack
    assert r.end_reason == END_STALLED and r.steps <= math.ceil(limit / sim.dt)
    assert task.failure_reason().startswith("run not clean: stalled: ")
    assert "behind the plan's drive profile" in task.failure_reason()
    rec = read_recording(task.recording)  # finished, with the fault in it
    assert rec.rows["/world/robot"] == r.steps
    assert any(row.text.startswith("fault at") for row in rec.texts("events"))


# --------------------------------------------------------------------------- Ctrl-C, end to end


def _cpu_seconds(pid: int) -> float:
    """CPU time (s, user + system, all threads) process ``pid`` has used so far (/proc, Linux)."""
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def load_factor() -> float:
    """How many runnable tasks share each core, at least 1: the 1-minute load average over the
    cores (the instantaneous count of runnable tasks jumps too much to scale a wait by)."""
    return max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))


class _Watch:
    """Bounds a wait on a child process without a fixed wall-clock limit.

    The child may use at most ``cpu_s`` seconds of CPU (user + system, from ``/proc``) from
    now: that is what a busy loop, or work it should not be doing, runs into, however
    loaded the machine. A child that hangs without using CPU is caught by a wall-time
    allowance that grows with the load measured while waiting: ``idle_s`` times
    :func:`load_factor` (its largest value so far), so two test runs sharing the cores
    stretch it instead of failing.
    """

    def __init__(self, proc, cpu_s: float, idle_s: float) -> None:
        self.proc, self.cpu_s, self.idle_s = proc, cpu_s, idle_s
        self.cpu0 = _cpu_seconds(proc.pid)
        self.t0 = time.monotonic()
        self.factor = load_factor()

    def check(self, what: str) -> None:
        """Kill the child and fail if it went over its CPU budget or its load-scaled wall allowance."""
        try:
            used = _cpu_seconds(self.proc.pid) - self.cpu0
        except (FileNotFoundError, ProcessLookupError):
            return  # it has just exited: the caller sees that next
        self.factor = max(self.factor, load_factor())
        waited = time.monotonic() - self.t0
        if used > self.cpu_s or waited > self.idle_s * self.factor:
            self.proc.kill()
            raise AssertionError(
                f"{what}: used {used:.2f} s of CPU (allowed {self.cpu_s:g} s) in {waited:.1f} s "
                f"(allowed {self.idle_s * self.factor:.1f} s at load factor {self.factor:.2f})"
            )


def _wait_for(predicate, proc, cpu_s: float) -> None:
    """Wait until ``predicate()``, the child using at most ``cpu_s`` s of CPU (see :class:`_Watch`)."""
    watch = _Watch(proc, cpu_s, idle_s=cpu_s)
    while not predicate():
        if proc.poll() is not None:
            raise AssertionError(f"exited early ({proc.returncode}): {proc.communicate()[1][-500:]}")
        watch.check("still waiting")
        time.sleep(0.02)


def _interrupt(proc) -> tuple[int, float, float, str]:
    """SIGINT ``proc``; its exit code, the wall seconds it took to exit, the
    CPU seconds it used after the signal, its stderr."""
    cpu_before = _cpu_seconds(proc.pid)
    watch = _Watch(proc, cpu_s=4 * STOP_CPU_S, idle_s=HANG_S)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    while True:  # os.wait4 (not proc.wait) for the child's resource usage
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        watch.check("still running after SIGINT")
        time.sleep(0.005)
    took = time.monotonic() - sent
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, took, usage.ru_utime + usage.ru_stime - cpu_before, proc.stderr.read()


#: The promise is "stops within a second". What is checked is what makes it
#: true without depending on the machine's load: after the signal the process
#: does only the work of closing what it wrote, well under STOP_CPU_S of CPU
#: (measured 0.03 s), and skips the interpreter's teardown (tests/test_cli.py:
#: it waits, without using much CPU, 0.3-2 s with rerun loaded; 0.3 s of CPU
#: and 1.4-2.3 s of wall time before arcpath.cli.exit_at_once). While waiting
#: for it to exit, the child is killed once it has used 4 STOP_CPU_S of CPU
#: (it is working, not stopping); the wall time is bounded only against a hang
#: that uses no CPU, by HANG_S times the measured load (:class:`_Watch`), so a
#: loaded machine stretches it rather than failing the test.
STOP_CPU_S = 0.25
HANG_S = 10.0
#: CPU seconds the child may use before its recording shows up (simulate: measured ~3 s;
#: demo, through its first task: ~10 s).
START_CPU_S = 60.0


@pytest.mark.skipif(sys.platform != "linux", reason="needs POSIX signals and /proc")
def test_a_child_that_keeps_working_after_sigint_is_caught_by_its_cpu_time():
    # The watch itself: a child that ignores SIGINT and spins is killed once it has used
    # 4 STOP_CPU_S of CPU, whatever the wall time that took on this machine.
    spin = "import signal; signal.signal(signal.SIGINT, signal.SIG_IGN); print(flush=True)\nwhile True: pass"
    proc = subprocess.Popen([sys.executable, "-c", spin], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline() == "\n"  # SIGINT is ignored from here on
    with pytest.raises(AssertionError, match=r"still running after SIGINT: used 1\.\d\d s of CPU \(allowed 1 s\)"):
        _interrupt(proc)
    assert proc.wait() == -signal.SIGKILL


@pytest.mark.skipif(sys.platform != "linux", reason="needs POSIX signals and /proc")
def test_sigint_during_simulate_exits_130_at_once_leaving_a_readable_partial(tmp_path):
    proc = subprocess.Popen(
        _command("simulate", "--route", "O", "A", "B", "C", "O"),
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    logs = tmp_path / "logs"
    _wait_for(lambda: logs.is_dir() and any(logs.glob("*.rrd.partial-*")), proc, START_CPU_S)  # recording started
    time.sleep(1.0)
    rc, took, cpu, err = _interrupt(proc)
    assert rc == 130
    assert cpu < STOP_CPU_S, f"used {cpu:.2f} s of CPU after SIGINT (exited {took:.2f} s after it)"
    files = sorted(logs.iterdir())
    assert len(files) == 1  # the temporary file renamed, nothing else
    partial = files[0]
    assert partial.name.startswith("cumcm2012-d-OABCO-length-") and partial.name.endswith(".partial.rrd")
    assert (
        err.strip().splitlines()[-1] == f"arcpath simulate: interrupted; partial recording kept at logs/{partial.name}"
    )
    rec = read_recording(partial)  # closed properly: readable to the end
    assert rec.rows["/world/robot"] > 0
    assert any(row.level == "ERROR" and "interrupted" in row.text for row in rec.texts("events"))


@pytest.mark.skipif(sys.platform != "linux", reason="needs POSIX signals and /proc")
def test_sigint_during_demo_keeps_finished_recordings_and_closes_the_partial_one(tmp_path):
    if not (REPO / "arcpath" / "commands" / "demo.py").exists():
        pytest.skip("arcpath demo is not there yet")
    proc = subprocess.Popen(
        _command("demo", "--logs", "out"), cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    logs = tmp_path / "out"

    def second_task_recording():
        done = [p for p in logs.glob("*.rrd") if not p.name.endswith(".partial.rrd")] if logs.is_dir() else []
        return bool(done) and any(logs.glob("*.rrd.partial-*"))

    _wait_for(second_task_recording, proc, 2 * START_CPU_S)
    time.sleep(1.0)
    rc, took, cpu, err = _interrupt(proc)
    assert rc == 130
    assert cpu < STOP_CPU_S, f"used {cpu:.2f} s of CPU after SIGINT (exited {took:.2f} s after it)"
    rrds = sorted(p for p in logs.glob("*.rrd"))
    partial = [p for p in rrds if p.name.endswith(".partial.rrd")]
    finished = [p for p in rrds if p not in partial]
    assert len(partial) == 1 and finished and not list(logs.glob("*.partial-*"))
    for path in finished:
        assert not any(row.level == "ERROR" for row in read_recording(path).texts("events"))
    cut = read_recording(partial[0])
    assert any(row.level == "ERROR" and "interrupted" in row.text for row in cut.texts("events"))
    assert "interrupted" in err


# --------------------------------------------------------------------------- full disks and failing writes


def _no_work(monkeypatch):
    import arcpath.session

    def boom(*args, **kwargs):
        raise AssertionError("worked although the recording cannot be written")

    monkeypatch.setattr(arcpath.session, "simulate", boom)
    return boom


def _free_space(monkeypatch, free: int):
    import shutil

    import arcpath.session

    usage = shutil.disk_usage(".")
    monkeypatch.setattr(
        arcpath.session.shutil, "disk_usage", lambda path: type(usage)(usage.total, usage.total - free, free)
    )


def test_a_full_disk_is_refused_before_planning(tmp_path, monkeypatch):
    import arcpath.session

    boom = _no_work(monkeypatch)
    monkeypatch.setattr(arcpath.session.Planner, "plan", boom)
    _free_space(monkeypatch, 0)
    rc, out, err = run_arcpath(["simulate", *SHORT, "--rrd", str(tmp_path / "x.rrd")])
    assert rc == EXIT_INPUT and out == ""
    assert err.count("\n") == 1 and "not enough free space" in err and "0.0 MB free" in err
    assert list(tmp_path.iterdir()) == []


def test_too_little_room_for_the_planned_run_is_refused_before_simulating(tmp_path, monkeypatch):
    _no_work(monkeypatch)
    scene = seed_scene()
    plan = Planner(scene).plan([scene.point("O"), scene.point("A")])
    need = recording_budget(plan)
    assert need >= RECORDING_BYTES_PER_STEP * plan.time * 240  # every step of the planned time at least
    _free_space(monkeypatch, need - 1)
    rc, _, err = run_arcpath(["simulate", "--route", "O", "A", "--rrd", str(tmp_path / "x.rrd")])
    assert rc == EXIT_INPUT and err.count("\n") == 1
    assert f"the recording may need {need / 1e6:.1f} MB" in err
    assert list(tmp_path.iterdir()) == []


def test_a_write_failure_during_the_run_is_one_line_and_keeps_what_was_written(tmp_path, monkeypatch):
    calls = []
    original = RunRecorder.log_steps

    def log_steps(self, chunk):
        calls.append(len(chunk["t"]))
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        original(self, chunk)

    monkeypatch.setattr(RunRecorder, "log_steps", log_steps)
    rc, out, err = run_arcpath(["simulate", *SHORT, "--rrd", str(tmp_path / "x.rrd")])
    partial = tmp_path / "x.partial.rrd"
    assert rc == EXIT_INPUT and out == "" and "Traceback" not in err
    assert err == (
        f"arcpath simulate: {tmp_path / 'x.rrd'}: writing the recording failed (No space left on device); "
        f"what was written is kept in {partial}\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.partial.rrd"]
    assert read_recording(partial).rows["/world/robot"] == calls[0]  # the first batch, closed properly


def test_other_recorder_errors_are_not_mistaken_for_a_full_disk(tmp_path, monkeypatch):
    def broken(self, chunk):
        raise RuntimeError("log_static() must be called before log_steps()")

    monkeypatch.setattr(RunRecorder, "log_steps", broken)
    with pytest.raises(RuntimeError, match="must be called before"):  # a bug: it keeps its traceback
        run_arcpath(["simulate", *SHORT, "--rrd", str(tmp_path / "x.rrd")])
    assert (tmp_path / "x.partial.rrd").is_file()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_disk_that_is_full_from_the_first_byte_fails_before_simulating(tmp_path, monkeypatch):
    """The recorder writes to ``<name>.partial-<pid>``; pointing that at /dev/full makes every write ENOSPC."""
    _no_work(monkeypatch)
    final = tmp_path / "x.rrd"
    os.symlink("/dev/full", final.with_name(f"{final.name}.partial-{os.getpid()}"))
    rc, _, err = run_arcpath(["simulate", *SHORT, "--rrd", str(final)])
    assert rc == EXIT_INPUT and err.count("\n") == 1
    assert "cannot write the recording" in err and "No space left on device" in err


@pytest.mark.skipif(sys.platform != "linux", reason="needs RLIMIT_FSIZE and SIGXFSZ")
def test_a_disk_filling_up_mid_run_ends_in_one_clear_line_end_to_end(tmp_path):
    """A real write failure in the recorder's writer thread: the process may
    write at most 300 kB per file (RLIMIT_FSIZE, SIGXFSZ ignored: EFBIG),
    past the static scene and plan (150-300 kB for the seed floor) and short of
    the whole run (about 760 kB), so the disk fills up mid-run. (When it fills
    up during the static part's blocking flush, rerun-sdk 0.41's file sink
    never finishes the flush: a known limit, not what this test is about.)"""
    import resource

    limit = 300_000

    def small_files():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = subprocess.run(
        _command("simulate", "--scene", str(SEED_SCENE), *SHORT, "--rrd", "x.rrd"),
        cwd=tmp_path,
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=small_files,
    )
    assert proc.returncode == EXIT_INPUT and proc.stdout == ""
    assert "Traceback" not in proc.stderr
    ours = [ln for ln in proc.stderr.splitlines() if ln.startswith("arcpath simulate: ")]
    assert len(ours) == 1 and ours[0].startswith("arcpath simulate: x.rrd: writing the recording failed (")
    assert ours[0].endswith("); what was written is kept in x.partial.rrd")
    kept = tmp_path / "x.partial.rrd"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.partial.rrd"]
    assert 0 < kept.stat().st_size <= limit and kept.read_bytes()[:3] == b"RRF"


# --------------------------------------------------------------------------- names from scene files


def test_a_scene_named_like_a_path_records_inside_logs(tmp_path, monkeypatch):
    text = SEED_SCENE.read_text(encoding="utf-8").replace('name = "cumcm2012-d"', 'name = "../../etc/passwd"')
    scene_file = tmp_path / "evil.toml"
    scene_file.write_text(text, encoding="utf-8")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    rc, out, err = run_arcpath(["simulate", "--scene", str(scene_file), "--route", "O", "30,20", "--json"])
    assert rc == 0, err
    written = pathlib.Path(json.loads(out)["rrd"])
    assert written.parent == pathlib.Path("logs") and written.name.startswith(".._.._etc_passwd-O30_20-length-")
    assert [p.name for p in work.rglob("*") if p.is_file()] == [written.name]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["evil.toml", "work"]
    assert read_recording(written).has("world/plan")
