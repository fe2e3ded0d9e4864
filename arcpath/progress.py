"""A small progress bar for long runs: on a terminal only, on stderr, throttled."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar = ProgressBar("simulating", enabled=None)``; ``bar(fraction)``; ``bar.close()``.

    ``enabled=None`` shows the bar only when ``stream`` is a terminal, so
    pipes, CI logs and ``--json`` output stay clean. Redraws at most every
    ``interval`` seconds (wall time).
    """

    def __init__(
        self,
        label: str,
        *,
        enabled: bool | None = None,
        stream: TextIO | None = None,
        width: int = 30,
        interval: float = 0.1,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(self.stream.isatty()) if enabled is None else enabled
        self.label = label
        self.width = width
        self.interval = interval
        self._last = -1.0
        self._start = time.monotonic()
        self._shown = False

    def __call__(self, fraction: float, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if fraction < 1.0 and now - self._last < self.interval:
            return
        self._last = now
        f = min(max(fraction, 0.0), 1.0)
        filled = round(f * self.width)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = now - self._start
        self.stream.write(f"\r{self.label} [{bar}] {100 * f:5.1f}% {elapsed:6.1f}s {note}".rstrip() + " ")
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        if self.enabled and self._shown:
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
