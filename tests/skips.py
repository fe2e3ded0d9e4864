"""The skips a CI run may have, and why; any other skip fails ``make test``.

``make test`` (and so CI) runs pytest with ``--strict-skips``: a test that
skips (a ``skipif`` mark, ``pytest.skip``, ``pytest.importorskip``, a module
skipped at collection) for a reason not listed here *fails*, saying so. A
dependency that quietly went missing (Dask, the rerun CLI), a platform check
gone wrong or a test that skips itself "for now" can no longer leave the
suite green. Add a skip here only with the reason it cannot run everywhere.
Plain ``pytest`` runs without the option (a skip is then only reported).
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass

__all__ = ["ALLOWED_SKIPS", "AllowedSkip", "allowed_skip"]


@dataclass(frozen=True, slots=True)
class AllowedSkip:
    """A skip in a test file matching ``where`` (a glob on the path from the repository root)
    whose reason starts with ``reason``."""

    where: str
    reason: str
    why: str


ALLOWED_SKIPS: tuple[AllowedSkip, ...] = (
    AllowedSkip(
        "tests/test_viewer.py",
        "no Vulkan driver here",
        "the headless viewer renders with Vulkan; a machine without a GPU needs mesa-vulkan-drivers, "
        "which .ci/run installs only where it is root with apt",
    ),
    AllowedSkip(
        "tests/test_files.py",
        "root can write anywhere",
        "a read-only directory cannot refuse root, so the permission error cannot be produced",
    ),
    AllowedSkip(
        "tests/test_simulate_cli.py",
        "needs POSIX permissions and a non-root user",
        "as above: root writes into a read-only folder",
    ),
    AllowedSkip(
        "tests/test_robust_planner.py",
        "two of the four transforms by default; all with --fuzz-long",
        "a budget: the long fuzz run (--fuzz-long) covers the other two",
    ),
    AllowedSkip(
        "tests/test_fuzz_scene.py",
        "several seconds of TOML parsing: runs with --fuzz-long",
        "a budget: a million-vertex file takes seconds to parse; the long fuzz run (--fuzz-long) covers it",
    ),
)


def allowed_skip(path: str, reason: str) -> AllowedSkip | None:
    """The entry that allows a skip in ``path`` (relative to the repository root) for ``reason``, or None."""
    reason = reason.removeprefix("Skipped: ").strip()
    for entry in ALLOWED_SKIPS:
        if fnmatch.fnmatch(path, entry.where) and reason.startswith(entry.reason):
            return entry
    return None
