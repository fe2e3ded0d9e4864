"""What each benchmark section hands back, and number formatting shared by them."""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

__all__ = [
    "PhaseTimer",
    "Section",
    "cpu_count_text",
    "cpu_model",
    "fmt_len",
    "fmt_ratio",
    "fmt_s",
    "load_average",
    "median",
]


@dataclass(frozen=True)
class Section:
    """One section of ``docs/benchmarks.md``.

    Attributes
    ----------
    title : the heading (without ``#``)
    body : markdown under it
    headline : one-line findings for the summary at the top
    data : the numbers behind it, for other sections and the headline
    seconds : wall time (s) the section took
    """

    title: str
    body: str
    headline: tuple[str, ...] = ()
    data: dict = field(default_factory=dict)
    seconds: float = 0.0


def median(xs: Sequence[float]) -> float:
    return statistics.median(xs) if len(xs) else math.nan


def fmt_s(x: float | None) -> str:
    """A duration (s) with a sensible unit."""
    if x is None or not math.isfinite(x):
        return "—"
    if x < 1e-3:
        return f"{x * 1e6:.0f} µs"
    if x < 1.0:
        return f"{x * 1e3:.1f} ms"
    return f"{x:.2f} s"


def fmt_len(x: float | None, digits: int = 4) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def fmt_ratio(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.0f}×" if x >= 100 else (f"{x:.1f}×" if x >= 1 else f"{x:.2f}×")


def cpu_model() -> str:
    """The CPU's model name (from ``/proc/cpuinfo``, else what ``platform`` knows)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cpu_count_text() -> str:
    """The CPUs this process may use, e.g. ``"2 usable of 8"``."""
    try:
        return f"{len(os.sched_getaffinity(0))} usable of {os.cpu_count()}"
    except AttributeError:
        return str(os.cpu_count())


def load_average() -> str:
    """The 1, 5 and 15 min load averages, e.g. ``"0.52, 0.61, 0.70"`` (``"n/a"`` where unknown)."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"


class PhaseTimer:
    """Exclusive wall time (s) per phase of the functions wrapped with :meth:`wrap`:
    a wrapped call inside another is counted once, in the inner one."""

    def __init__(self, phases: Sequence[str]) -> None:
        self.times: dict[str, float] = dict.fromkeys(phases, 0.0)
        self._stack: list[list] = []

    def wrap(self, phase: str, fn: Callable, classify: Callable | None = None) -> Callable:
        """``fn`` timed as ``phase`` (or as ``classify(args, kwargs)``)."""

        def timed(*args, **kw):
            name = classify(args, kw) if classify else phase
            frame = [name, time.perf_counter(), 0.0]  # phase, start, time spent in inner calls
            self._stack.append(frame)
            try:
                return fn(*args, **kw)
            finally:
                self._stack.pop()
                spent = time.perf_counter() - frame[1]
                self.times[name] += spent - frame[2]
                if self._stack:
                    self._stack[-1][2] += spent

        return timed
