"""Range checks shared by the parameter dataclasses of every package."""

from __future__ import annotations

import math

__all__ = ["check_range"]


def check_range(owner: str, name: str, value: float, lo: float, hi: float = math.inf, *, lo_open: bool) -> None:
    """Raise ``ValueError("<owner>.<name> must be finite and > lo ..., got value")``
    unless ``value`` is a finite number above ``lo`` (at least ``lo`` when not
    ``lo_open``) and at most ``hi``."""
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (value > lo if lo_open else value >= lo)
    if not (ok and value <= hi):
        bound = f"> {lo}" if lo_open else f">= {lo}"
        if math.isfinite(hi):
            bound += f" and <= {hi}"
        raise ValueError(f"{owner}.{name} must be finite and {bound}, got {value!r}")
