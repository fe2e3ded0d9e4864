"""Output paths: can a file be created here, before any work is done?

One check for every output (recordings, figures, tables, the demo's logs):
the nearest directory that exists on the way to the target, and whether a
file can really be created in it.
"""

from __future__ import annotations

import pathlib
import tempfile

__all__ = ["nearest_existing", "unwritable_reason"]


def nearest_existing(path: pathlib.Path) -> pathlib.Path:
    """``path`` itself if it exists, else its nearest existing ancestor (missing
    directories on the way are made when the output is written)."""
    existing = path if str(path) else pathlib.Path(".")
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    return existing


def unwritable_reason(directory: pathlib.Path) -> str | None:
    """Why no file can be created in ``directory``, or None when one can.

    A temporary file is made and removed there, which also catches read-only
    file systems and the superuser's blind spots that ``os.access`` misses.
    """
    if not directory.is_dir():
        return f"{directory} is not a directory"
    try:
        with tempfile.TemporaryFile(dir=directory, prefix=".arcpath-write-check-"):
            pass
    except OSError as err:
        return err.strerror or type(err).__name__
    return None
