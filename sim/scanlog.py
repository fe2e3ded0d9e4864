"""Which sensor scans a run keeps for its recording: every ``k``-th, about two a second.

A scan of 360 beams is up to 360 hit points; a recording keeps the hits of
one scan each :data:`SCAN_LOG_PERIOD` s (``k = scan_log_every(rate)``), about
2 x 4 kB a second, so the file stays small (:meth:`RunRecorder.log_online`
draws them). Units: s, Hz, u.
"""

from __future__ import annotations

import numpy as np

from arcpath.planner.scene import SensorParams

from .sensor import Scan
from .types import SensedScan

__all__ = ["SCAN_LOG_PERIOD", "ScanLog", "scan_log_every"]

#: Time (s) between the scans kept for the recording.
SCAN_LOG_PERIOD = 0.5


def scan_log_every(rate: float) -> int:
    """``k``: keep every ``k``-th scan of a sensor scanning at ``rate`` (Hz),
    about one each :data:`SCAN_LOG_PERIOD` s (every scan at 2 Hz or slower).

    >>> scan_log_every(10.0), scan_log_every(25.0), scan_log_every(1.0)
    (5, 12, 1)
    """
    return max(1, round(rate * SCAN_LOG_PERIOD))


class ScanLog:
    """The scans kept of a run's sensor (``params``; None: no sensor, nothing kept):
    the 1st, the ``(k + 1)``-th, ... of those given to :meth:`add`."""

    def __init__(self, params: SensorParams | None) -> None:
        self.every = scan_log_every(params.rate) if params is not None else 1
        self.kept: list[SensedScan] = []
        self._seen = 0

    def add(self, scan: Scan, hits: np.ndarray | None = None) -> None:
        """One more scan; ``hits`` are its hit points (u, (k, 2)) if already computed."""
        if self._seen % self.every == 0:
            self.kept.append(SensedScan(scan.t, scan.origin, scan.hit_points() if hits is None else hits))
        self._seen += 1
