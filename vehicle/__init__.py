"""The tractor-semitrailer: parameters, the one kinematic model, plant, geometry."""

from vehicle.params import BodyOutline, VehicleParams

__all__ = ["BodyOutline", "VehicleParams"]
