"""The straight reverse into the slot: its certificate against the exact distances (issue 19).

The reverse leg of the paper manoeuvre is certified for every trailer turned about the
kingpin within ``straighten_hitch_deg`` (the residual hitch the tracker holds). Here: that
certificate is a lower bound of the exact distance of every such trailer, densely sampled
(twice as fine as the certificate's own grid) and at every rotation of a grid, and
how far it lies below the exact distance of the stop pose.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.curves.legs import LegTrace
from planner.manoeuvres.paper_result import paper_traces
from planner.plan import plan
from planner.settings import PlanTask
from vehicle.clearance import certify_path_clearance
from vehicle.distance import yard_signed_distances


@pytest.fixture(scope="module", params=[0.5, 1.3], ids=["stop-0.5", "stop-1.3"])
def reverse(request: pytest.FixtureRequest) -> tuple[PlanTask, LegTrace]:
    from scenarios import load
    from scenarios.spec.convert import plan_settings, plan_task

    scenario = load("paper-yard", [f"tracker.stop_margin_m={request.param}"])
    task = plan_task(scenario)
    res = plan(task, plan_settings(scenario))
    assert res.success, res.reason
    return task, paper_traces(res, task)[-1]


def _certified(task: PlanTask, tr: LegTrace) -> dict[str, float]:
    assert task.vehicle is not None and task.yard is not None
    return certify_path_clearance(tr.s, tr.states, tr.kappa_bound, task.vehicle, task.yard,
                                  heading_error_rad=tr.heading_error_rad).by_obstacle_m


def _dense_family(tr: LegTrace, per_interval: int = 2, angles: int = 9) -> np.ndarray:
    """The straight reverse (a line, the rig aligned) between the certificate's samples too,
    with the trailer turned about the kingpin by every angle of a grid over the tolerance."""
    st = tr.states
    t = np.linspace(0.0, 1.0, per_interval + 1)[:-1]
    rows = (st[:-1, None, :] + t[None, :, None] * (st[1:, None, :] - st[:-1, None, :]))
    line = np.vstack([rows.reshape(-1, 5), st[-1:]])
    turned = [line + np.array([0.0, 0.0, 0.0, a, 0.0])
              for a in np.linspace(-tr.heading_error_rad, tr.heading_error_rad, angles)]
    return np.vstack(turned)


def test_the_certificate_is_below_every_exact_distance_of_the_family(reverse) -> None:
    task, tr = reverse
    assert tr.kappa_bound == 0.0 and tr.heading_error_rad > 0.0
    assert np.ptp(tr.states[:, 2]) == 0.0 and np.array_equal(tr.states[:, 2], tr.states[:, 3])
    certified = _certified(task, tr)
    exact = yard_signed_distances(_dense_family(tr), task.vehicle, task.yard).min(axis=(0, 2))
    for name, value in zip(task.yard.names, exact, strict=True):
        assert certified[name] <= value, name


def _stop_gap_m(task: PlanTask, tr: LegTrace) -> float:
    """Exact distance of the stop pose to the boundary (the slot's back wall) less the
    certified clearance to the boundary over the reverse."""
    stop = yard_signed_distances(tr.states[-1:], task.vehicle, task.yard)
    return float(stop[:, -1, 0].min()) - _certified(task, tr)["boundary"]


def test_the_stop_pose_certificate_loses_what_the_heading_tolerance_costs(reverse) -> None:
    # today's model: a 1° turn of the trailer moves its rear corner 1.275 m·sin 1° ≈ 2.2 cm
    # towards the back wall, plus the rotation grid's ≤ 4 mm
    task, tr = reverse
    half_width = task.vehicle.trailer.width_m / 2
    assert 0.0 < _stop_gap_m(task, tr) <= half_width * math.sin(tr.heading_error_rad) + 4e-3


@pytest.mark.xfail(strict=True, reason="issue 19: the stop-pose certificate within 2 cm needs "
                   "the trailer within ~0.8° of the line at the stop; the reverse is still "
                   "certified with the whole straighten_hitch_deg (1°) all along")
def test_the_stop_pose_certificate_is_within_2_cm(reverse) -> None:
    task, tr = reverse
    assert _stop_gap_m(task, tr) <= 0.02
