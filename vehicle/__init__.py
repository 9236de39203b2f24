"""The tractor-semitrailer: parameters, the one kinematic model, plant, geometry, yards."""

from vehicle.params import BodyOutline, Limits, VehicleParams
from vehicle.simulate import Mismatch, Noise, Plant
from vehicle.yard import Obstacle, Slot, Yard, dock_yard

__all__ = ["BodyOutline", "Limits", "Mismatch", "Noise", "Obstacle", "Plant", "Slot",
           "VehicleParams", "Yard", "dock_yard"]
