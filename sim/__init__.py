"""Physics simulation of a differential-drive robot tracking a planned path (pymunk)."""

from .disturb import Disturbance
from .params import RobotParams, SimParams
from .run import simulate
from .types import END_REASONS, EVENT_KINDS, STEP_KEYS, Event, Recorder, SimResult, Trace

__all__ = [
    "END_REASONS",
    "EVENT_KINDS",
    "STEP_KEYS",
    "Disturbance",
    "Event",
    "Recorder",
    "RobotParams",
    "SimParams",
    "SimResult",
    "Trace",
    "simulate",
]
