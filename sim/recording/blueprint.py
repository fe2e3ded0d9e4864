"""The default blueprint (view layout) of a run's recording."""

from __future__ import annotations

import rerun.blueprint as rrb

__all__ = ["run_blueprint"]


def run_blueprint() -> rrb.Blueprint:
    """The world beside the time series and the event log."""
    def series(name: str, *keys: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin="/metrics", contents=[f"/metrics/{k}" for k in keys])

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(name="World", origin="/", contents=["/world/**"]),
            rrb.Vertical(
                series("Speed vs limit (u/s)", "speed", "speed_limit"),
                series("Clearance (u)", "clearance", "clearance_required"),
                series("Cross-track error (u)", "cross_track_error"),
                rrb.Tabs(
                    series("Wheels (u/s)", "wheel_left", "wheel_right"),
                    series("Turn radius (u)", "turn_radius"),
                ),
                rrb.TextLogView(name="Events", origin="/events"),
                row_shares=[3, 2, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )
