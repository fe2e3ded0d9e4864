"""The default blueprint (view layout) of a run's recording, built for the run.

The map is a 3D view of the ``z = 0`` plane seen from above (+x right, +y up,
``RIGHT_HAND_Z_UP``), so the viewer's hover readout and bounds are scene
coordinates. Every time series shows the whole run (its visible time range
is the whole ``sim_time`` timeline, not a window around the cursor) on a fixed
y range that includes 0 and the run's limit lines. Lengths u, speeds u/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import rerun.blueprint as rrb

from .names import SIM_TIMELINE

__all__ = ["VIEW_NAMES", "PlotRanges", "map_view", "run_blueprint", "series_view"]

#: Names of the views :func:`run_blueprint` declares (tests and the viewer test look for them).
VIEW_NAMES = (
    "Map",
    "Speed vs limit (u/s)",
    "Clearance (u)",
    "Cross-track error (u)",
    "Turn radius (log10 u)",
    "Wheels (u/s)",
    "Plan",
    "Events",
)


@dataclass(frozen=True, slots=True)
class PlotRanges:
    """Fixed y ranges of the time-series views and the map's camera.

    Attributes
    ----------
    bounds : (xmin, ymin, xmax, ymax), u
        The floor; the camera looks down at its centre from high enough to
        show all of it.
    speed_max : u/s, > 0
        Top speed ``v0``; the speed and wheel plots reach 1.25 times it.
    clearance : u, >= 0
        Required clearance; the clearance plot shows 0 to 4 times it.
    cross_track_max : u, > 0
        Top of the cross-track error plot.
    radius_log10 : (lo, hi), log10 u
        Range of the turn-radius plot.
    cross_track_tolerance : u, >= 0
        The tracking tolerance line of the cross-track plot (0: none).
    speed_seen : u/s
        Top speed the run reached (``-inf`` before the run): the speed plot
        reaches 1.1 times it, so an overspeed is not clipped.
    clearance_seen : (min, max), u
        Least and largest clearance of the run (``(inf, -inf)`` before it):
        the clearance plot reaches 1.25 times the least, so the closest
        approach shows even where the run never comes near the required line.
    cross_track_seen : u, >= 0
        Largest cross-track error of the run (0 before it): with one, the
        plot is fitted to 1.25 times it and the tolerance, whichever is larger.
    wheels_seen : (min, max), u/s
        Slowest and fastest wheel speed of the run (``(inf, -inf)`` before
        it): the wheel plot is fitted to them, so its axis has labelled ticks.
    """

    bounds: tuple[float, float, float, float]
    speed_max: float
    clearance: float
    cross_track_max: float
    radius_log10: tuple[float, float] = (0.0, 3.25)
    cross_track_tolerance: float = 0.0
    speed_seen: float = -math.inf
    clearance_seen: tuple[float, float] = (math.inf, -math.inf)
    cross_track_seen: float = 0.0
    wheels_seen: tuple[float, float] = (math.inf, -math.inf)

    def wheels_range(self) -> tuple[float, float]:
        """Range of the wheel plot (u/s): before the run -0.25 to 1.5 times ``v0``; after it 0 (or
        1.1 times the slowest wheel if it ran backwards) to 1.1 times the fastest."""
        lo, hi = self.wheels_seen
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return -0.25 * 1.25 * self.speed_max, 1.5 * 1.25 * self.speed_max
        return min(0.0, 1.1 * lo), max(1.1 * hi, 0.1 * self.speed_max)

    def speed_top(self) -> float:
        """Top of the speed plot (u/s): 1.25 v0, or 1.1 times the fastest speed seen if higher."""
        return max(1.25 * self.speed_max, 1.1 * self.speed_seen)

    def clearance_top(self) -> float:
        """Top of the clearance plot (u): 4 times the required clearance (10 u without one), or
        1.25 times the least clearance seen if higher (capped at 1.05 times the largest seen)."""
        top = 4.0 * self.clearance if self.clearance > 0 else 10.0
        lo, hi = self.clearance_seen
        if math.isfinite(lo) and 1.25 * lo > top:
            top = max(top, min(1.25 * lo, 1.05 * hi))
        return top

    def cross_track_top(self) -> float:
        """Top of the cross-track plot (u): ``cross_track_max`` before the run; after it, 1.25
        times the larger of the largest error seen and the tolerance, so both lines show."""
        if self.cross_track_seen > 0 or self.cross_track_tolerance > 0:
            return 1.25 * max(self.cross_track_seen, self.cross_track_tolerance)
        return self.cross_track_max


def map_view(bounds: tuple[float, float, float, float], name: str = "Map") -> rrb.Spatial3DView:
    """The floor ``bounds`` (xmin, ymin, xmax, ymax; u) seen from straight above its centre, +y up."""
    xmin, ymin, xmax, ymax = bounds
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    # The default field of view is about 55 degrees: a height of 1.12 times the
    # larger side shows the whole floor with a small margin.
    height = 1.12 * max(xmax - xmin, ymax - ymin, 1.0)
    return rrb.Spatial3DView(
        name=name,
        origin="/world",
        contents=["/world/**"],
        line_grid=rrb.LineGrid3D(visible=False),
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=(cx, cy, height),
            look_target=(cx, cy, 0.0),
            eye_up=(0.0, 1.0, 0.0),
        ),
    )


def series_view(
    name: str, entities: list[str], lo: float, hi: float, corner: rrb.Corner2D = rrb.Corner2D.RightBottom
) -> rrb.TimeSeriesView:
    """A time series of ``entities`` over the whole run on the fixed y range ``lo`` to ``hi``."""
    whole_run = rrb.VisibleTimeRange(
        SIM_TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.infinite(),
    )
    return rrb.TimeSeriesView(
        name=name,
        origin="/",
        contents=entities,
        time_ranges=[whole_run],
        axis_x=rrb.TimeAxis(
            view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())
        ),
        # 2 % below the low end, so a series at 0 (a perfect track, a stop) shows above the axis line
        axis_y=rrb.ScalarAxis(range=(lo - 0.02 * (hi - lo), hi), zoom_lock=False),
        plot_legend=rrb.PlotLegend(corner=corner, visible=True),
    )


def run_blueprint(r: PlotRanges) -> rrb.Blueprint:
    """The map beside the whole-run time series, the plan summary and the event log."""
    # Each limit line is a ``limits/`` entity: the viewer draws series in entity-path order, so it
    # goes under the series it bounds, which shows where the two are equal.
    speed = series_view("Speed vs limit (u/s)", ["/limits/speed", "/metrics/speed"], 0.0, r.speed_top())
    clearance = series_view("Clearance (u)", ["/limits/clearance", "/metrics/clearance"], 0.0, r.clearance_top())
    cross = series_view(
        "Cross-track error (u)",
        ["/limits/cross_track", "/metrics/cross_track_error"],
        0.0,
        r.cross_track_top(),
        rrb.Corner2D.RightTop,
    )
    radius = series_view("Turn radius (log10 u)", ["/plots/turn_radius_log10"], *r.radius_log10)
    wheels = series_view("Wheels (u/s)", ["/metrics/wheel_left", "/metrics/wheel_right"], *r.wheels_range())
    return rrb.Blueprint(
        rrb.Horizontal(
            map_view(r.bounds),
            rrb.Vertical(
                speed,
                clearance,
                rrb.Tabs(radius, cross, wheels),
                rrb.Horizontal(
                    rrb.TextDocumentView(name="Plan", origin="/plan/summary"),
                    rrb.TextLogView(name="Events", origin="/events"),
                    column_shares=[2, 3],
                ),
                row_shares=[3, 2, 2, 2],
            ),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=False,
    )
