"""Display colours (RGBA) and series labels of a recording: no rerun calls here."""

from __future__ import annotations

__all__ = ["BOUNDS", "EVENT_COLORS", "EVENT_DEFAULT", "GREY", "HAZARD", "PLAN", "POINT", "ROBOT", "SERIES_STYLE", "TRAIL"]

# Display colours (RGBA) and 2D draw orders (higher is drawn on top).
GREY = (110, 110, 110, 255)
BOUNDS = (60, 60, 60, 255)
HAZARD = (255, 150, 40, 200)
PLAN = (40, 110, 230, 255)
TRAIL = (30, 160, 80, 255)
ROBOT = (220, 40, 40, 255)
POINT = (20, 20, 20, 255)
EVENT_COLORS = {
    "rollover": (200, 0, 200, 255),
    "collision": (230, 0, 0, 255),
    "clearance": (255, 120, 0, 255),
    "fault": (120, 0, 200, 255),
}
EVENT_DEFAULT = (230, 190, 0, 255)
SERIES_STYLE = {
    "speed": ("speed (u/s)", (40, 110, 230, 255)),
    "speed_limit": ("speed limit (u/s)", (220, 40, 40, 255)),
    "turn_radius": ("turn radius (u)", (90, 90, 90, 255)),
    "cross_track_error": ("cross-track error (u)", (150, 60, 200, 255)),
    "clearance": ("clearance (u)", (30, 160, 80, 255)),
    "clearance_required": ("required clearance (u)", (220, 40, 40, 255)),
    "wheel_left": ("left wheel (u/s)", (0, 150, 150, 255)),
    "wheel_right": ("right wheel (u/s)", (200, 120, 0, 255)),
}

