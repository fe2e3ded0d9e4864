"""The error every map reader raises: one line naming the file, the field and what is wrong."""

from __future__ import annotations

from arcpath.planner.errors import InputFileError

__all__ = ["MapError"]


class MapError(InputFileError):
    """A map file (or an import option for it) is unusable; exit code 2.

    The message is ``"source: field: detail"``, e.g.
    ``maps/floor.yaml: occupied_thresh: must be in [0, 1], got 1.5``.
    """
