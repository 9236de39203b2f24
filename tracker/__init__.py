"""The closed loop: phased reference, NMPC tracker, plant simulation, metrics."""

from tracker.closed_loop import TrackingError, TrackResult, run
from tracker.metrics import TrackMetrics
from tracker.nmpc import NmpcTracker, StepResult
from tracker.reference import PhaseReference, Reference, RefWindow, SampledPath, Slot
from tracker.settings import (
    InputWeights,
    ParkTolerances,
    PhaseWeights,
    StateWeights,
    TrackerSettings,
    TrackerWeights,
)

__all__ = [
    "InputWeights",
    "NmpcTracker",
    "ParkTolerances",
    "PhaseReference",
    "PhaseWeights",
    "RefWindow",
    "Reference",
    "SampledPath",
    "Slot",
    "StateWeights",
    "StepResult",
    "TrackMetrics",
    "TrackResult",
    "TrackerSettings",
    "TrackerWeights",
    "TrackingError",
    "run",
]
