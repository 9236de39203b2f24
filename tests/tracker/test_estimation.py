"""Online trailer-length estimation: the estimator on plant data, and the closed loop with a
trailer 10 % longer (or shorter) than the controller's model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from scenarios import load, run_scenario
from tests.tracker.conftest import start_state
from tracker.closed_loop import run
from tracker.estimation import TrailerLengthEstimator
from tracker.nmpc import NmpcTracker
from tracker.paths import clothoid_path
from tracker.reference import Reference, Slot
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams
from vehicle.simulate import Mismatch, Noise, Plant

NOISE = Noise(position_m=0.02, heading_deg=0.2)
MISMATCH_NOISE = ("plant.mismatch.trailer_wheelbase_scale=1.1", "plant.noise.position_m=0.02",
                  "plant.noise.heading_deg=0.2")


def _weave(params: VehicleParams, scale: float, speed: float, noise: Noise | None,
           steps: int = 400) -> TrailerLengthEstimator:
    """Drive the plant with a slow steering weave; the estimator fed what the loop sees."""
    plant = Plant(params, np.zeros(5), Mismatch(trailer_wheelbase_scale=scale), noise, seed=7)
    est = TrailerLengthEstimator(params.lengths, 0.1)
    est.update(plant.measure(), 0.0)
    amplitude = 0.3 if speed > 0 else 0.05  # reversing: gently, it is unstable open loop
    for k in range(steps):
        target = amplitude * math.sin(0.15 * k * 0.1)
        rate = float(np.clip((target - plant.state[4]) / 0.1, -0.4, 0.4))
        plant.step(np.array([speed, rate]), 0.1)
        est.update(plant.measure(), speed)
    return est


@pytest.mark.parametrize(("scale", "speed"), [(1.1, 1.0), (0.9, 1.0), (1.1, -1.0), (1.0, 1.0)])
def test_estimate_converges_on_noisy_plant_data(params: VehicleParams, scale: float,
                                                speed: float) -> None:
    est = _weave(params, scale, speed, NOISE)
    true_l1 = scale * params.trailer_wheelbase_m
    assert est.windows_used > 100
    assert abs(est.trailer_length - true_l1) <= 0.01 * true_l1
    assert abs(est.lengths[2] - true_l1) <= 0.01 * true_l1 + est.resolution
    assert est.lengths[:2].tolist() == params.lengths[:2].tolist()  # L0, a as nominal


def test_without_excitation_the_model_stays_nominal(params: VehicleParams) -> None:
    plant = Plant(params, np.zeros(5), Mismatch(trailer_wheelbase_scale=1.1), NOISE, seed=1)
    est = TrailerLengthEstimator(params.lengths, 0.1)
    for _ in range(300):  # straight ahead: Δθ1 is noise only
        plant.step(np.array([1.0, 0.0]), 0.1)
        est.update(plant.measure(), 1.0)
    assert est.windows_used == 0
    assert est.lengths.tolist() == params.lengths.tolist()


def test_estimate_is_bounded_and_skips_bad_measurements(params: VehicleParams) -> None:
    est = _weave(params, 2.0, 1.0, None)
    assert est.trailer_length == pytest.approx(est.bounds[1])
    assert est.bounds == pytest.approx((0.75 * 10.0, 1.35 * 10.0))
    before = est.trailer_length
    assert est.update(np.full(5, np.nan), 1.0) == before
    est.reset()
    assert est.trailer_length == params.trailer_wheelbase_m and est.windows_used == 0
    with pytest.raises(ValueError, match="TrailerLengthEstimator"):
        TrailerLengthEstimator(params.lengths, 0.1, forgetting=1.5)


def test_setting_must_be_a_bool() -> None:
    with pytest.raises(ValueError, match=r"TrackerSettings.estimate_trailer_length must be "
                                         r"true or false, got 'yes'"):
        TrackerSettings(estimate_trailer_length="yes")  # type: ignore[arg-type]


@pytest.mark.parametrize("estimate", [True, False])
def test_longer_trailer_is_parked_at_the_stop_with_the_estimate(params: VehicleParams,
                                                                estimate: bool) -> None:
    settings = TrackerSettings(solver="rti", estimate_trailer_length=estimate)
    path = clothoid_path(start=(-10.0, 10.0, 30.0))
    ref = Reference(path, Slot(0.0, 0.0, 90.0, 3.6, 16.0), params, settings)
    plant = Plant(params, start_state(path), Mismatch(trailer_wheelbase_scale=1.1), NOISE,
                  seed=3)
    result = run(ref, NmpcTracker(params, settings), plant, envelope=False)
    m = result.metrics
    if estimate:
        assert result.status == "parked", result.reason
        assert abs(m.final_stop_error_m) <= 0.05
        assert abs(result.model_trailer_length_m[-1] - 11.0) <= 0.05
    else:  # the nominal model stops the real trailer 0.1·L1 too deep
        assert result.status == "not_parked" and not result.checks["stop"]
        assert abs(m.final_stop_error_m + 1.0) < 0.1
        assert np.all(result.model_trailer_length_m == 10.0)
    assert abs(m.final_lateral_error_m) <= 0.05 and abs(m.final_heading_error_deg) <= 0.6


def test_nominal_trailer_keeps_the_nominal_model(params: VehicleParams) -> None:
    on = TrackerSettings(solver="rti")
    off = dataclasses.replace(on, estimate_trailer_length=False)
    path = clothoid_path(start=(-10.0, 10.0, 30.0))
    runs = []
    for settings in (on, off):
        ref = Reference(path, Slot(0.0, 0.0, 90.0, 3.6, 16.0), params, settings)
        runs.append(run(ref, NmpcTracker(params, settings), Plant(params, start_state(path)),
                        envelope=False))
    assert np.all(runs[0].model_trailer_length_m == 10.0)
    np.testing.assert_array_equal(runs[0].inputs, runs[1].inputs)


@pytest.mark.parametrize("name", ["dock-alley", "paper-perpendicular", "paper-yard"])
def test_mismatch_and_noise_are_parked(name: str) -> None:
    # issue 11's target: +10 % trailer length, 2 cm / 0.2° noise, parked within 2× the
    # nominal errors (lateral 0.1 m, heading 0.6°), no contact
    outcome = run_scenario(load(name, MISMATCH_NOISE))
    tr = outcome.tracking
    assert tr is not None
    assert tr.status == "parked", tr.reason
    m = tr.metrics
    assert abs(m.final_lateral_error_m) <= 0.1 and abs(m.final_heading_error_deg) <= 0.6
    assert abs(m.final_stop_error_m) <= 0.1
    if tr.clearance is not None:
        assert not tr.clearance.contact and tr.checks["no_contact"]
