"""A small progress bar for long runs: on a terminal only, on stderr, throttled."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar", "format_duration", "time_left"]


def format_duration(seconds: float) -> str:
    """``seconds`` in the unit that keeps it readable: ``"40 s"``, ``"12 min"``, ``"3.2 h"``, ``"2.1 days"``."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 172_800:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86_400:.1f} days"


def time_left(elapsed: float, fraction: float) -> str:
    """The wall time left of a job ``fraction`` (0..1, > 0) done in ``elapsed`` s, at the rate so far."""
    return format_duration(elapsed * (1.0 - fraction) / fraction)


class ProgressBar:
    """``bar = ProgressBar("simulating", enabled=None)``; ``bar(fraction)``; ``bar.close()``.

    ``enabled=None`` shows the bar only when ``stream`` is a terminal, so
    pipes, CI logs and ``--json`` output stay clean. Redraws at most every
    ``interval`` seconds (wall time). Once ``eta_after`` s have passed, it
    also shows the time left, from the rate measured so far.
    """

    def __init__(
        self,
        label: str,
        *,
        enabled: bool | None = None,
        stream: TextIO | None = None,
        width: int = 30,
        interval: float = 0.1,
        eta_after: float = 2.0,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(self.stream.isatty()) if enabled is None else enabled
        self.label = label
        self.width = width
        self.interval = interval
        self.eta_after = eta_after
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
        if 0.0 < f < 1.0 and elapsed >= self.eta_after:
            note = f"{time_left(elapsed, f)} left {note}"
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
