"""An independent dense check of clearance certificates (shapely, not ``vehicle.distance``).

``integrate_path`` builds a motion in arc length by RK4 on the shared hitch ODE;
``dense_clearance`` measures, with shapely, the signed clearance of both bodies to every
obstacle of a yard at every given state. A test samples a motion 10× finer than the
certificate's samples and checks the certified bound never exceeds the dense minimum.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from shapely.geometry import LinearRing, Polygon

from vehicle.geometry import tractor_polygon, trailer_polygon
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams
from vehicle.yard import BOUNDARY, Yard


def _slope(q: np.ndarray, kappa: float, direction: float, lengths: np.ndarray) -> np.ndarray:
    th0, th1 = q[2], q[3]
    return np.array([direction * np.cos(th0), direction * np.sin(th0), direction * kappa,
                     float(trailer_heading_slope(th0, th1, kappa, direction, lengths))])


def integrate_path(start: tuple[float, float, float, float], length_m: float, n: int,
                   kappa: Callable[[float], float], params: VehicleParams,
                   direction: float = 1.0, substeps: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Arc lengths (n,) and states (n, 5) of the rig driving ``kappa(s)`` from ``start``.

    ``start`` is (x, y, θ0, θ1); δ is set from κ. RK4 with ``substeps`` steps per sample.
    """
    s = np.linspace(0.0, length_m, n)
    q = np.asarray(start, dtype=float)
    out = np.zeros((n, 5))
    out[0, :4] = q
    h = (s[1] - s[0]) / substeps if n > 1 else 0.0
    lengths = params.lengths
    for i in range(1, n):
        for j in range(substeps):
            a = s[i - 1] + j * h
            k1 = _slope(q, kappa(a), direction, lengths)
            k2 = _slope(q + h / 2 * k1, kappa(a + h / 2), direction, lengths)
            k3 = _slope(q + h / 2 * k2, kappa(a + h / 2), direction, lengths)
            k4 = _slope(q + h * k3, kappa(a + h), direction, lengths)
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i, :4] = q
    out[:, 4] = np.arctan(np.array([kappa(float(v)) for v in s]) * params.tractor_wheelbase_m)
    return s, out


def dense_clearance(states: np.ndarray, params: VehicleParams, yard: Yard) -> dict[str, float]:
    """Least clearance per obstacle name over ``states`` (N, 5), measured with shapely.

    Apart: the exact gap. Overlapping an obstacle or leaving the boundary: ``-inf`` (contact);
    the check only needs to know the certificate is not above the truth.
    """
    out = {name: np.inf for name in yard.names}
    shapes = {o.name: Polygon(o.polygon) for o in yard.obstacles}
    area = Polygon(yard.boundary) if yard.boundary is not None else None
    ring = LinearRing(yard.boundary) if yard.boundary is not None else None
    for state in np.asarray(states, dtype=float).reshape(-1, 5):
        for body in (tractor_polygon(state, params), trailer_polygon(state, params)):
            for name, shape in shapes.items():
                d = -np.inf if body.intersection(shape).area > 0.0 else body.distance(shape)
                out[name] = min(out[name], float(d))
            if area is not None and ring is not None:
                d = float(body.distance(ring)) if area.covers(body) else -np.inf
                out[BOUNDARY] = min(out[BOUNDARY], d)
    return out
