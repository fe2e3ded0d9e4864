"""The command line runs OpenBLAS on one thread unless told otherwise
(``arcpath.cli.single_threaded_blas``): set for the process's own command
line only, before NumPy loads, and a user's OPENBLAS_NUM_THREADS wins."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from arcpath import cli


def test_sets_one_thread_unless_the_user_said_otherwise():
    env: dict[str, str] = {}
    cli.single_threaded_blas(env)
    assert env == {"OPENBLAS_NUM_THREADS": "1"}
    env = {"OPENBLAS_NUM_THREADS": "4"}
    cli.single_threaded_blas(env)
    assert env == {"OPENBLAS_NUM_THREADS": "4"}


def test_only_the_process_command_line_sets_it(monkeypatch: pytest.MonkeyPatch):
    seen = []
    monkeypatch.setattr(cli, "single_threaded_blas", lambda environ: seen.append(environ is os.environ))
    monkeypatch.setattr(cli, "_run", lambda argv: 0)
    assert cli.main(["plan"]) == 0
    assert seen == []  # a library caller's process is left alone
    assert cli.main() == 0
    assert seen == [True]


@pytest.mark.parametrize(("given", "want"), [(None, 1), ("2", 2)])
def test_numpy_loaded_after_it_runs_that_many_threads(given, want):
    code = (
        "import os; from arcpath.cli import single_threaded_blas; single_threaded_blas(os.environ); "
        "import numpy; from threadpoolctl import threadpool_info; "
        "print(max(i['num_threads'] for i in threadpool_info() if i['internal_api'] == 'openblas'))"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert int(out.stdout) == want
