"""``--strict-skips`` (``make test``, CI): a skip not allowed in tests/skips.py fails the run."""

from __future__ import annotations

import os
import subprocess
import sys

from .common import REPO
from .skips import ALLOWED_SKIPS, allowed_skip


def test_the_allowed_skips_are_allowed_only_where_they_are_listed():
    assert allowed_skip("tests/test_viewer.py", "Skipped: no Vulkan driver here (software Vulkan: ...)") is not None
    assert allowed_skip("tests/test_files.py", "root can write anywhere") is not None
    assert allowed_skip("tests/test_sweep.py", "no Vulkan driver here") is None  # the right reason, elsewhere
    # what a missing dependency looks like: never allowed
    assert allowed_skip("tests/test_sweep.py", "could not import 'dask.distributed': No module named 'dask'") is None
    assert allowed_skip("tests/test_recording.py", "no rerun CLI in this environment") is None
    assert allowed_skip("tests/test_faults.py", "needs POSIX signals and /proc") is None
    assert all(e.why and (REPO / e.where).is_file() for e in ALLOWED_SKIPS)  # each says why, each file exists


def _dask_test(tmp_path, *options: str) -> subprocess.CompletedProcess:
    """One Dask test of tests/test_sweep.py with Dask made to look missing: a ``dask``
    package without ``distributed`` first on the path."""
    shadow = tmp_path / "shadow" / "dask"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("")
    env = dict(os.environ, PYTHONPATH=str(tmp_path / "shadow"))
    cmd = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *options]
    cmd += ["tests/test_sweep.py::test_unusable_scheduler_is_one_line_exit_2", "-k", "nonsense", "-rs"]
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=600, check=False)


def test_a_missing_dependency_fails_the_run_with_strict_skips(tmp_path):
    strict = _dask_test(tmp_path, "--strict-skips")
    assert strict.returncode == 1, strict.stdout[-2000:]
    assert "unexpected skip" in strict.stdout and "could not import 'dask.distributed'" in strict.stdout
    assert "1 failed" in strict.stdout


def test_without_the_option_the_same_skip_is_only_reported(tmp_path):
    plain = _dask_test(tmp_path)
    assert plain.returncode == 0, plain.stdout[-2000:]
    assert "1 skipped" in plain.stdout and "could not import 'dask.distributed'" in plain.stdout
