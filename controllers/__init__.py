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
    "Command",
    "Pose",
    "Projection",
    "PurePursuitController",
    "PursuitParams",
    "SpeedProfile",
    "body_speeds",
    "curvature_command",
    "curvature_speed_limit",
    "feed_forward_curvature",
    "find_lookahead",
    "lookahead_distance",
    "path_pose",
    "project_progress",
    "project_segment",
    "pursuit_curvature",
    "regulated_speed",
    "speed_limit_profile",
    "wheel_speeds",
]
