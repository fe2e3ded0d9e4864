"""Display colours (RGBA), sizes and series labels of a recording: no rerun calls here.

Every colour is chosen to read on both the viewer's dark (default) and light
background: mid-luminance, saturated hues, no near-black or near-white.
"""

from __future__ import annotations

__all__ = [
    "APPEARED",
    "BOUNDS",
    "BROKEN",
    "EMPTY",
    "EVENT_COLORS",
    "EVENT_DEFAULT",
    "EVENT_LEVELS",
    "EVENT_RANK",
    "FLEET_COLORS",
    "GREY",
    "HAZARD",
    "HEADING",
    "LIMIT_STYLE",
    "LOADED",
    "MOVER",
    "MOVER_TRAIL",
    "PLAN",
    "PLAN_DIM",
    "POINT",
    "QUEUE_STYLE",
    "REPLAN",
    "ROBOT",
    "SCAN",
    "SERIES_STYLE",
    "SHIFT_EVENT_LEVELS",
    "TRAIL",
    "TURN_RADIUS_STYLE",
]

GREY = (150, 150, 150, 255)
BOUNDS = (130, 130, 140, 255)
HAZARD = (240, 140, 40, 220)
PLAN = (50, 120, 255, 255)
TRAIL = (30, 175, 80, 255)  # the driven path, opaque and wider than the plan it covers
ROBOT = (235, 40, 60, 255)
HEADING = (225, 150, 0, 255)  # amber: over the blue plan and beside the red robot
POINT = (200, 70, 220, 255)
# A floor that changes (sim/online.py): the walkers in teal (nothing else on the map is), their
# recent path a translucent tail; the sensor's hits in amber-yellow, small; the path planned
# while driving in cyan over the blue plan, which dims once superseded; an obstacle that
# appeared in raspberry, apart from the grey ones known from the start and the orange hazard.
MOVER = (0, 160, 160, 255)
MOVER_TRAIL = (0, 160, 160, 150)
SCAN = (225, 175, 0, 255)
REPLAN = (0, 175, 215, 255)
PLAN_DIM = (50, 120, 255, 110)
APPEARED = (200, 50, 110, 255)
EVENT_COLORS = {
    "rollover": (200, 0, 200, 255),
    "collision": (230, 0, 0, 255),
    "clearance": (255, 120, 0, 255),
    "overspeed": (255, 60, 140, 255),
    "fault": (140, 60, 230, 255),
    "stop": (230, 60, 200, 255),
}
EVENT_DEFAULT = (200, 160, 0, 255)
#: Rerun TextLog level of each event kind (a kind not listed is WARN).
EVENT_LEVELS = {
    "goal": "INFO",
    "waypoint": "INFO",
    "overspeed": "WARN",
    "rollover": "WARN",
    "clearance": "WARN",
    "collision": "ERROR",
    "fault": "ERROR",
    "stop": "WARN",
    "replan": "INFO",
    "no path": "WARN",
    "blocked": "ERROR",
}
SERIES_STYLE = {
    "speed": ("speed (u/s)", (50, 120, 255, 255)),
    "speed_limit": ("speed limit (u/s)", (235, 50, 50, 255)),
    "turn_radius": ("turn radius (u)", (140, 140, 140, 255)),
    "cross_track_error": ("cross-track error (u)", (170, 80, 230, 255)),
    "clearance": ("clearance (u)", (30, 190, 90, 255)),
    "clearance_required": ("required clearance (u)", (235, 50, 50, 255)),
    "wheel_left": ("left wheel (u/s)", (0, 170, 170, 255)),
    "wheel_right": ("right wheel (u/s)", (230, 130, 0, 255)),
}
#: Label and colour of the display-only ``plots/turn_radius_log10`` series.
TURN_RADIUS_STYLE = ("log10 turn radius (log10 u)", (140, 140, 140, 255))
#: Robot colours of a fleet, in turn: one green, nothing near the hazard orange or the obstacles'
#: grey, at least 32 apart in CIELAB (Delta E 1976) and a contrast >= 2.7 on both themes.
FLEET_COLORS = (
    (40, 110, 240, 255),  # blue
    (215, 35, 70, 255),  # crimson
    (30, 160, 60, 255),  # green
    (140, 70, 230, 255),  # violet
    (0, 150, 200, 255),  # sky
    (230, 80, 160, 255),  # pink
    (120, 80, 40, 255),  # brown
    (0, 120, 120, 255),  # dark teal
)
#: Label and colour of each display-only limit line ``limits/<key>`` (drawn under its series).
LIMIT_STYLE = {
    "speed": ("speed limit (u/s)", (235, 50, 50, 255)),
    "clearance": ("required clearance (u)", (235, 50, 50, 255)),
    "cross_track": ("tracking tolerance (u)", (235, 50, 50, 255)),
}
#: Which event's label wins where markers crowd (lower first): the worst findings first.
EVENT_RANK = {
    "collision": 0,
    "fault": 0,
    "rollover": 1,
    "clearance": 2,
    "delay": 2,
    "overspeed": 3,
    "wait": 4,
    "stop": 4,
}

#: A shift's robot disc: carrying a load (picked, not yet dropped), empty, or broken down. Amber and
#: slate read on both themes and apart from the fleet's robot colours (the heading arrow keeps those);
#: broken is the collision red's darker magenta, which nothing else on the floor uses.
LOADED = (245, 165, 20, 255)
EMPTY = (120, 140, 170, 255)
BROKEN = (200, 0, 120, 255)
#: Label and colour of the shift's queue series ``metrics/queue/<key>``: tasks released and not yet
#: picked up (open), and picked up, not yet dropped (carried).
QUEUE_STYLE = {
    "open": ("open tasks", (215, 35, 70, 255)),
    "carried": ("tasks carried", (245, 165, 20, 255)),
}
#: TextLog level of each shift milestone and event kind (a kind not listed is WARN).
SHIFT_EVENT_LEVELS = {
    "picked": "INFO",
    "dropped": "INFO",
    "repaired": "INFO",
    "breakdown": "WARN",
    "collision": "ERROR",
    "fault": "ERROR",
}
