"""Metrics on hand-built trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.tracker.conftest import straight_path
from tracker.metrics import compute_metrics, point_to_polyline_distance
from tracker.reference import Reference, Slot
from vehicle.geometry import swept_envelope
from vehicle.params import VehicleParams


def test_point_to_polyline_is_exact_not_nearest_vertex() -> None:
    poly = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    pts = np.array([[5.0, 0.3],    # above the middle of the first segment
                    [-3.0, 4.0],   # beyond the first vertex: distance to the vertex
                    [12.0, 5.0],   # right of the second segment
                    [10.0, 0.0]])  # on a vertex
    assert point_to_polyline_distance(pts, poly) == pytest.approx([0.3, 5.0, 2.0, 0.0])
    with pytest.raises(ValueError, match="at least 2 vertices"):
        point_to_polyline_distance(pts, poly[:1])


def test_metrics_of_a_known_trajectory() -> None:
    params = VehicleParams()
    L1, a = params.trailer_wheelbase_m, params.coupling_offset_m
    slot = Slot(x_m=0.0, y_m=0.0, heading_deg=90.0, width_m=3.6, depth_m=16.0)
    path = straight_path(0.0, 30.0, 90.0, 20.0, ds=2.0)  # coarse: exactness must not suffer
    ref = Reference(path, slot, params)
    h = math.pi / 2
    # Forward: 0.1 m left of the path (x = -0.1), ending 0.02 m short and 0.5° off.
    n_fwd = 11
    ys = np.linspace(30.0, 49.98, n_fwd)
    fwd = np.column_stack([np.full(n_fwd, -0.1), ys, np.full(n_fwd, h), np.full(n_fwd, h),
                           np.zeros(n_fwd)])
    fwd[-1, 2] = h + math.radians(0.5)
    # Reverse: straight down the slot line, ending with the trailer axle 0.03 m right of the
    # line (x = +0.03 is to the right of the outward direction +y), 0.2° off, 0.04 m short.
    stop_axle_y = ref.stop_station
    ys_rev = np.linspace(45.0, stop_axle_y + 0.04 + L1 - a, 6)
    rev = np.column_stack([np.full(6, 0.03), ys_rev, np.full(6, h), np.full(6, h), np.zeros(6)])
    rev[-1, 3] = h + math.radians(0.2)
    rev[-1, 2] = h + math.radians(0.2)
    rev[-1, 4] = math.radians(3.0)
    states = np.vstack([fwd, rev])
    n = states.shape[0] - 1
    phases = np.array(["forward"] * (n_fwd - 1) + ["reverse"] * (n - n_fwd + 1))
    inputs = np.zeros((n, 2))
    inputs[3, 1] = math.radians(-7.0)
    times = np.full(n, 0.002)
    times[-1] = 0.010
    fallbacks = np.zeros(n, dtype=bool)
    fallbacks[[2, 5]] = True
    env = swept_envelope(rev[:-1], params)  # the straight part: clearance known exactly
    m = compute_metrics(np.arange(n + 1) * 0.1, states, inputs, phases, times, fallbacks, ref,
                        {"forward": n_fwd - 1, "reverse": n}, env)
    assert m.forward_max_cross_track_m == pytest.approx(0.1)
    assert m.forward_rms_cross_track_m == pytest.approx(0.1)
    assert m.forward_end_position_error_m == pytest.approx(math.hypot(0.1, 0.02))
    assert m.forward_end_heading_error_deg == pytest.approx(0.5)
    # The last trailer axle: kingpin at (0.03 + a cos, ...), axle L1 behind along θ1.
    axle_x = 0.03 + a * math.cos(rev[-1, 2]) - L1 * math.cos(rev[-1, 3])
    assert m.final_lateral_error_m == pytest.approx(-axle_x)
    assert m.final_heading_error_deg == pytest.approx(0.2)
    assert m.final_hitch_deg == pytest.approx(0.0, abs=1e-12)
    assert m.final_stop_error_m == pytest.approx(0.04, abs=2e-3)  # 0.2° tilt moves the axle
    assert m.max_steer_deg == pytest.approx(3.0)
    assert m.max_steer_rate_deg_s == pytest.approx(7.0)
    assert m.step_time_median_ms == pytest.approx(2.0)
    assert m.step_time_max_ms == pytest.approx(10.0)
    assert m.fallbacks == 2
    assert math.isnan(m.straighten_end_hitch_deg)
    # Trailer 2.55 m wide, 0.03 m right of centre in a 3.6 m slot: 1.8 - 1.275 - 0.03.
    assert m.min_wall_clearance_m == pytest.approx(0.495, abs=1e-9)
