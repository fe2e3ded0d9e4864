"""The text summary of a run on a changing floor says what happened online (arcpath/session.py)."""

from __future__ import annotations

import math

from arcpath.session import online_line
from arcpath.sim.types import OnlineStats


def _stats(**kw) -> OnlineStats:
    base = dict(stops=2, mover_contacts=0, contacts_at_rest=1, min_mover_gap=0.75, scans=40, time_held=3.0)
    return OnlineStats(**{**base, **kw})


def test_replans_latency_stops_and_contacts_are_in_one_line() -> None:
    line = online_line(_stats(replans=4, replan_attempts=5, replan_ms={"p50": 21.4, "p99": 39.0, "max": 40.2}))
    assert line == (
        "  online: 4 replans of 5 plannings (p50 21 ms, max 40 ms), 2 protective stops, "
        "mover contacts 0 moving / 1 at rest, closest to a mover 0.750 u"
    )


def test_blocked_and_no_movers() -> None:
    line = online_line(_stats(replans=0, replan_attempts=1, min_mover_gap=math.inf, blocked=True, stops=1))
    assert "closest" not in line and line.endswith("1 protective stop, mover contacts 0 moving / 1 at rest, BLOCKED")
    assert "0 replans of 1 planning," in line and "(p50" not in line
