"""The closed loop: phased reference, NMPC tracker, plant simulation, metrics."""

from tracker.backends import Backend, IpoptBackend, RtiBackend, RtiCBackend
from tracker.closed_loop import run
from tracker.estimation import TrailerLengthEstimator
from tracker.formulation import Formulation
from tracker.metrics import TrackMetrics
from tracker.nmpc import NmpcTracker
from tracker.reference import PhaseReference, Reference, RefWindow, SampledPath, Slot
from tracker.results import (
    TRACK_STATUSES,
    BackendResult,
    StepResult,
    TrackingError,
    TrackResult,
    TrackStatus,
)
from tracker.settings import (
    InputWeights,
    ParkTolerances,
    PhaseWeights,
    StateWeights,
    TrackerSettings,
    TrackerWeights,
)

__all__ = [
    "TRACK_STATUSES",
    "Backend",
    "BackendResult",
    "Formulation",
    "InputWeights",
    "IpoptBackend",
    "NmpcTracker",
    "ParkTolerances",
    "PhaseReference",
    "PhaseWeights",
    "RefWindow",
    "Reference",
    "RtiBackend",
    "RtiCBackend",
    "SampledPath",
    "Slot",
    "StateWeights",
    "StepResult",
    "TrackMetrics",
    "TrackResult",
    "TrackStatus",
    "TrackerSettings",
    "TrackerWeights",
    "TrackingError",
    "TrailerLengthEstimator",
    "run",
]
