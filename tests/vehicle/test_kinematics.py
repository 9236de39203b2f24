"""The shared kinematic model: closed-form behaviour, integrator order, numeric = symbolic."""

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from vehicle.kinematics import (
    dynamics,
    dynamics_function,
    hitch_angle,
    rk4_step,
    steady_state_hitch,
    step_function,
    trailer_axle,
)
from vehicle.params import VehicleParams
from vehicle.simulate import Plant

PARAMS = VehicleParams()


def _independent_dynamics(x, u, lengths):
    """The model as plain numpy, written separately from vehicle.kinematics."""
    L0, a, L1 = lengths
    _, _, th0, th1, delta = x
    v, rate = u
    w0 = v * np.tan(delta) / L0
    return np.array([v * np.cos(th0), v * np.sin(th0), w0,
                     (v * np.sin(th0 - th1) + a * w0 * np.cos(th0 - th1)) / L1, rate])


def test_numeric_and_casadi_evaluations_agree_to_1e12():
    rng = np.random.default_rng(7)
    f_sx = dynamics_function(PARAMS, sym="SX")
    f_mx = dynamics_function(None, sym="MX")
    for _ in range(50):
        x = rng.uniform([-50, -50, -3, -3, -0.6], [50, 50, 3, 3, 0.6])
        u = rng.uniform([-3, -0.4], [3, 0.4])
        expected = _independent_dynamics(x, u, PARAMS.lengths)
        np.testing.assert_allclose(dynamics(x, u, PARAMS.lengths), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.asarray(f_sx(x, u)).ravel(), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.asarray(f_mx(x, u, PARAMS.lengths)).ravel(), expected,
                                   rtol=0, atol=1e-12)


def test_symbolic_dynamics_returns_casadi_column():
    x = ca.SX.sym("x", 5)
    out = dynamics(x, ca.SX.sym("u", 2), PARAMS.lengths)
    assert isinstance(out, ca.SX) and out.shape == (5, 1)


def test_straight_driving_keeps_trailer_aligned():
    plant = Plant(PARAMS, [0, 0, 0.3, 0.3, 0.0])
    for _ in range(200):
        plant.step([PARAMS.forward_speed_mps, 0.0], 0.1)
    assert abs(hitch_angle(plant.state)) < 1e-12
    assert plant.state[1] == pytest.approx(200 * 0.1 * PARAMS.forward_speed_mps * math.sin(0.3))


def test_forward_driving_straightens_an_initial_hitch():
    plant = Plant(PARAMS, [0, 0, 0.0, 0.2, 0.0])
    for _ in range(600):
        plant.step([PARAMS.forward_speed_mps, 0.0], 0.1)
    assert abs(hitch_angle(plant.state)) < 1e-3


@pytest.mark.parametrize("offset", [0.3, 0.0, -0.5])
def test_steady_circle_hitch_converges_to_closed_form(offset):
    params = VehicleParams(coupling_offset_m=offset)
    radius = 15.0
    delta = math.atan(params.tractor_wheelbase_m / radius)
    plant = Plant(params, [0, 0, 0, 0, delta])
    for _ in range(900):  # about ten laps' worth of trailer settling at 10 km/h
        plant.step([params.forward_speed_mps, 0.0], 0.5)
    expected = steady_state_hitch(radius, params.lengths)
    assert hitch_angle(plant.state) == pytest.approx(expected, abs=1e-6)
    # and the trailer axle then runs on the circle of radius √(R² + a² − L1²)
    centre = np.array([0.0, radius])
    r_axle = np.linalg.norm(trailer_axle(plant.state, params.lengths) - centre)
    assert r_axle == pytest.approx(math.sqrt(radius**2 + offset**2 - params.trailer_wheelbase_m**2),
                                   abs=1e-5)


def test_reversing_straight_with_small_hitch_diverges():
    plant = Plant(PARAMS, [0, 0, 0.0, -0.01, 0.0])
    psi = [abs(hitch_angle(plant.state))]
    for _ in range(10):
        for _ in range(10):
            plant.step([-PARAMS.reverse_speed_mps, 0.0], 0.1)
        psi.append(abs(hitch_angle(plant.state)))
    assert all(b > a for a, b in itertools.pairwise(psi))
    assert psi[-1] > 2 * psi[0]


def test_rk4_converges_at_fourth_order_against_the_plant():
    x0 = np.array([0.0, 0.0, 0.2, -0.1, 0.1])
    u = np.array([2.5, 0.2])
    plant = Plant(PARAMS, x0, rtol=1e-13, atol=1e-13)
    reference = plant.step(u, 2.0)
    errors = [np.linalg.norm(rk4_step(x0, u, PARAMS.lengths, 2.0, substeps=n) - reference)
              for n in (4, 8, 16)]
    orders = [math.log2(a / b) for a, b in itertools.pairwise(errors)]
    assert all(3.7 < p < 4.3 for p in orders), orders


def test_step_function_matches_rk4_step():
    F = step_function(PARAMS, 0.1, substeps=2)
    x0 = np.array([1.0, 2.0, 0.3, 0.1, -0.2])
    u = np.array([1.5, 0.1])
    np.testing.assert_allclose(np.asarray(F(x0, u)).ravel(),
                               rk4_step(x0, u, PARAMS.lengths, 0.1, 2), atol=1e-12)


def test_step_function_rejects_bad_arguments():
    with pytest.raises(ValueError, match="dt must be"):
        step_function(PARAMS, 0.0)
    with pytest.raises(ValueError, match="substeps"):
        step_function(PARAMS, 0.1, substeps=0)
    with pytest.raises(ValueError, match="sym must be"):
        dynamics_function(PARAMS, sym="DM")  # type: ignore[arg-type]


def test_steady_state_needs_radius_longer_than_trailer():
    with pytest.raises(ValueError, match="no steady state"):
        steady_state_hitch(5.0, PARAMS.lengths)
