"""Test-wide setup: keep rerun (and anything else) out of the real home directory."""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

_HOME = tempfile.mkdtemp(prefix="arcpath-test-home-")
for _var in ("HOME", "XDG_CONFIG_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME", "XDG_STATE_HOME"):
    os.environ[_var] = os.path.join(_HOME, _var.lower()) if _var != "HOME" else _HOME
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["RERUN_ANALYTICS"] = "off"


@pytest.fixture
def private_home(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """A HOME (and XDG folders) of the test's own, with rerun's analytics off: for the tests
    that run rerun, which may write config or analytics there."""
    home = tmp_path_factory.mktemp("home")
    monkeypatch.setenv("HOME", str(home))
    for var in ("XDG_CONFIG_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME", "XDG_STATE_HOME"):
        monkeypatch.setenv(var, str(home / var.lower()))
    monkeypatch.setenv("RERUN_ANALYTICS", "off")


def pytest_unconfigure(config: pytest.Config) -> None:
    # The run's HOME goes with it: every run used to leave one in the temp directory.
    shutil.rmtree(_HOME, ignore_errors=True)


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--fuzz-long", action="store_true", help="run the fuzz and property tests with large budgets")
    parser.addoption(
        "--strict-skips",
        action="store_true",
        help="fail every skip not allowed in tests/skips.py (make test and CI run with it)",
    )


def _unexpected_skip(config: pytest.Config, report: pytest.CollectReport | pytest.TestReport) -> None:
    """Turn ``report`` into a failure if it is a skip that tests/skips.py does not allow (--strict-skips)."""
    if not (report.skipped and config.getoption("--strict-skips")) or hasattr(report, "wasxfail"):
        return
    from .skips import allowed_skip

    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        where, line, reason = str(longrepr[0]), longrepr[1], str(longrepr[2])
    else:
        where, line, reason = report.nodeid.split("::")[0], None, str(longrepr)
    path = report.nodeid.split("::")[0]
    if allowed_skip(path, reason) is None:
        report.outcome = "failed"
        at = f" ({where}:{line})" if line is not None else ""
        report.longrepr = (
            f"unexpected skip{at}: {reason.removeprefix('Skipped: ')}\n"
            "(--strict-skips: allow a skip only in tests/skips.py, with the reason it cannot run everywhere)"
        )


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    outcome = yield
    _unexpected_skip(item.config, outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector):
    outcome = yield
    _unexpected_skip(collector.config, outcome.get_result())


@pytest.fixture(scope="module")
def seed():
    """The bundled seed scene (a module may define its own ``seed`` instead)."""
    from .common import seed_scene

    return seed_scene()


@pytest.fixture(scope="module")
def planner(seed):
    """A Planner on the seed scene, its tangent graphs shared by the module's tests."""
    from arcpath.planner.plan import Planner

    return Planner(seed)
