"""Vehicle parameters, the plant's actuators and noise, footprints and envelopes."""

import math

import numpy as np
import pytest

from vehicle.geometry import (
    min_clearance,
    slot_walls,
    swept_envelope,
    tractor_polygon,
    trailer_polygon,
)
from vehicle.params import BodyOutline, VehicleParams
from vehicle.simulate import SUBSAMPLES, Mismatch, Noise, Plant

PARAMS = VehicleParams()


def test_defaults_and_derived_limits():
    assert PARAMS.min_turning_radius_m == pytest.approx(3.8 / math.tan(math.radians(35)))
    assert PARAMS.max_sharpness_per_m2 == pytest.approx(0.0413, abs=1e-4)
    assert PARAMS.forward_speed_mps == pytest.approx(10 / 3.6)


@pytest.mark.parametrize(("change", "match"), [
    ({"tractor_wheelbase_m": 0.0}, "tractor_wheelbase_m must be a finite number > 0"),
    ({"trailer_wheelbase_m": float("nan")}, "trailer_wheelbase_m"),
    ({"max_steer_deg": 90.0}, "max_steer_deg must be < 90"),
    ({"max_hitch_deg": 95.0}, "max_hitch_deg must be <= 90"),
    ({"coupling_offset_m": 12.0}, "coupling_offset_m"),
])
def test_invalid_parameters_are_named(change, match):
    with pytest.raises(ValueError, match=match):
        VehicleParams(**change)


def test_body_outline_validation():
    with pytest.raises(ValueError, match="rear_overhang_m"):
        BodyOutline(6.0, 2.5, 7.0)


def test_mismatch_scales_the_true_model():
    plant = Plant(PARAMS, np.zeros(5), mismatch=Mismatch(trailer_wheelbase_scale=1.1))
    assert plant.true_params.trailer_wheelbase_m == pytest.approx(11.0)
    with pytest.raises(ValueError, match="trailer_wheelbase_scale"):
        Mismatch(trailer_wheelbase_scale=0.0)


def test_actuators_saturate_steering_rate_and_angle():
    plant = Plant(PARAMS, np.zeros(5))
    for _ in range(40):
        plant.step([1.0, 10.0], 0.1)  # ask for far more than the actuator can
    assert plant.state[4] == pytest.approx(PARAMS.max_steer_rad)
    plant = Plant(PARAMS, np.zeros(5))
    plant.step([1.0, 10.0], 0.1)
    assert plant.state[4] == pytest.approx(PARAMS.max_steer_rate_radps * 0.1)


def test_noise_is_seeded_and_has_the_set_spread():
    noise = Noise(position_m=0.02, heading_deg=0.2)
    a = Plant(PARAMS, np.zeros(5), noise=noise, seed=3)
    b = Plant(PARAMS, np.zeros(5), noise=noise, seed=3)
    samples = np.array([a.measure() for _ in range(4000)])
    np.testing.assert_array_equal(samples[:5], np.array([b.measure() for _ in range(5)]))
    assert samples[:, 0].std() == pytest.approx(0.02, rel=0.05)
    assert samples[:, 2].std() == pytest.approx(math.radians(0.2), rel=0.05)
    assert np.all(samples[:, 4] == 0.0)
    with pytest.raises(ValueError, match="position_m"):
        Noise(position_m=-1.0)


def test_footprints_are_where_the_axles_are():
    state = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    tractor = tractor_polygon(state, PARAMS)
    trailer = trailer_polygon(state, PARAMS)
    assert tractor.area == pytest.approx(6.2 * 2.5)
    assert tractor.bounds == pytest.approx((-1.0, -1.25, 5.2, 1.25))
    # trailer axle 10 m behind the kingpin, which is 0.3 m ahead of the tractor rear axle
    assert trailer.bounds == pytest.approx((-9.7 - 2.4, -1.275, -9.7 + 11.2, 1.275))


def test_swept_envelope_covers_every_footprint_and_walls_clear():
    states = np.array([[0.0, y, math.pi / 2, math.pi / 2, 0.0] for y in np.linspace(20, 30, 11)])
    env = swept_envelope(states, PARAMS)
    for s in states:
        assert env.covers(tractor_polygon(s, PARAMS))
        assert env.covers(trailer_polygon(s, PARAMS))
    walls = slot_walls(0.0, 0.0, 90.0, 3.6, 16.0)
    assert walls[0].bounds == pytest.approx((1.8, -16.0, 1.8, 0.0))
    # a truck driving straight up the centre line, trailer entering the slot: 1.8 − 1.275
    inside = np.array([[0.0, y, math.pi / 2, math.pi / 2, 0.0] for y in np.linspace(0, 20, 21)])
    assert min_clearance(swept_envelope(inside, PARAMS), walls) == pytest.approx(0.525, abs=1e-9)


@pytest.mark.parametrize("lag", [0.0, 0.3])
def test_a_step_reports_its_true_states_at_equal_spacing(lag: float) -> None:
    # The samples within a step are the states a plant stepping a quarter at a time reaches.
    x0 = [1.0, 2.0, 0.3, 0.2, 0.1]
    whole, quarters = Plant(VehicleParams(), x0, steer_lag_s=lag), Plant(VehicleParams(), x0,
                                                                        steer_lag_s=lag)
    end = whole.step([1.5, 0.05], 0.2)
    assert whole.last_substates is not None and whole.last_substates.shape == (SUBSAMPLES, 5)
    expected = [quarters.step([1.5, 0.05], 0.2 / SUBSAMPLES) for _ in range(SUBSAMPLES)]
    np.testing.assert_allclose(whole.last_substates, np.array(expected), atol=1e-8)
    np.testing.assert_array_equal(whole.last_substates[-1], end)
