"""Peer planners in venvs of their own, and the workers that run inside them.

The libraries arcpath is compared with must never be dependencies of
arcpath, so each lives in ``bench/.venv-<name>`` (gitignored), created here
with ``python -m venv`` and filled with ``pip install``. A worker script from
``bench/workers/`` runs in that venv: it reads one JSON job on stdin and
prints one JSON object on stdout. It never imports arcpath.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["BENCH", "WORKERS", "PeerEnv", "WorkerError", "WorkerTimeout", "ensure_env", "run_worker"]

BENCH = Path(__file__).resolve().parent
WORKERS = BENCH / "workers"
#: Longest a venv's creation and install may take (s).
INSTALL_TIMEOUT_S = 900.0


@dataclass(frozen=True, slots=True)
class PeerEnv:
    """A peer's venv: ``python`` is set when it is usable, ``error`` says why not.

    ``install_s`` is the wall time (s) spent creating it in this run (0 when reused).
    """

    name: str
    requirements: tuple[str, ...]
    python: Path | None
    error: str | None
    install_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.python is not None


class WorkerError(RuntimeError):
    """A worker exited with an error or printed no JSON."""


class WorkerTimeout(WorkerError):
    """A worker ran past its time limit and was stopped."""


def _last_lines(text: str, n: int = 3) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip() and not ln.startswith("WARNING: Location")]
    return " / ".join(lines[-n:]) if lines else "(no output)"


def ensure_env(name: str, requirements: tuple[str, ...], probe: str, *, log=print) -> PeerEnv:
    """The venv ``bench/.venv-<name>`` with ``requirements`` installed and ``probe``
    (a Python statement, e.g. ``import ompl.base``) running cleanly in it.

    An existing venv whose recorded requirements match and whose probe passes
    is reused; otherwise it is (re)created. Failures are returned, not raised:
    ``error`` carries the last lines of pip's or the probe's output.
    """
    root = BENCH / f".venv-{name}"
    python = root / "bin" / "python"
    stamp = root / ".bench-requirements"
    wanted = "\n".join(requirements)

    def probe_error() -> str | None:
        res = subprocess.run([str(python), "-c", probe], check=False, capture_output=True, text=True, timeout=300)
        return None if res.returncode == 0 else f"`{probe}` failed: {_last_lines(res.stderr)}"

    if python.exists() and stamp.exists() and stamp.read_text() == wanted and probe_error() is None:
        return PeerEnv(name, requirements, python, None)
    t0 = time.perf_counter()
    log(f"  creating {root.relative_to(BENCH.parent)}: pip install {' '.join(requirements)}")
    try:
        res = subprocess.run(
            [sys.executable, "-m", "venv", "--clear", str(root)],
            check=False,
            capture_output=True,
            text=True,
            timeout=INSTALL_TIMEOUT_S,
        )
        if res.returncode != 0:
            return PeerEnv(name, requirements, None, f"python -m venv failed: {_last_lines(res.stderr)}")
        res = subprocess.run(
            [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", *requirements],
            check=False,
            capture_output=True,
            text=True,
            timeout=INSTALL_TIMEOUT_S,
        )
        if res.returncode != 0:
            return PeerEnv(
                name,
                requirements,
                None,
                f"pip install {' '.join(requirements)} failed: {_last_lines(res.stderr + res.stdout)}",
            )
    except subprocess.TimeoutExpired:
        return PeerEnv(name, requirements, None, f"install took over {INSTALL_TIMEOUT_S:g} s")
    err = probe_error()
    if err is not None:
        return PeerEnv(name, requirements, None, err, time.perf_counter() - t0)
    stamp.write_text(wanted)
    return PeerEnv(name, requirements, python, None, time.perf_counter() - t0)


def run_worker(env: PeerEnv, script: str, job: dict, *, timeout_s: float) -> dict:
    """Run ``bench/workers/<script>`` in ``env`` on ``job``; its JSON answer.

    Raises :class:`WorkerTimeout` past ``timeout_s`` (the worker is killed) and
    :class:`WorkerError` when it fails.
    """
    if env.python is None:
        raise WorkerError(f"{env.name} is not installed: {env.error}")
    try:
        res = subprocess.run(
            [str(env.python), str(WORKERS / script)],
            input=json.dumps(job),
            check=False,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        raise WorkerTimeout(f"{script} stopped after {timeout_s:g} s") from None
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("{")]
    if res.returncode != 0 or not lines:
        raise WorkerError(f"{script} failed ({res.returncode}): {_last_lines(res.stderr)}")
    return json.loads(lines[-1])
