"""Path-tracking controllers (pure pursuit with speed regulation); planner types only."""

from .drive import body_speeds, wheel_speeds
from .params import PursuitParams
from .pursuit import (
    Command,
    Pose,
    Projection,
    PurePursuitController,
    curvature_command,
    feed_forward_curvature,
    find_lookahead,
    lookahead_distance,
    path_pose,
    project_progress,
    project_segment,
    pursuit_curvature,
)
from .speed_profile import SpeedProfile, curvature_speed_limit, regulated_speed, speed_limit_profile

__all__ = [
    "PursuitParams",
    "Pose",
    "Command",
    "Projection",
    "PurePursuitController",
    "lookahead_distance",
    "find_lookahead",
    "project_segment",
    "project_progress",
    "pursuit_curvature",
    "curvature_command",
    "feed_forward_curvature",
    "path_pose",
    "SpeedProfile",
    "speed_limit_profile",
    "curvature_speed_limit",
    "regulated_speed",
    "wheel_speeds",
    "body_speeds",
]
