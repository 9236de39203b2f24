"""The alley dock is frame-free by construction: a mirrored, translated or rotated yard is the
same numerical problem (:mod:`planner.manoeuvres.frame`), so it gets the same verdict, the same
legs and the same path, mapped."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from planner import Planner, PlanResult
from planner.curves import metrics
from planner.curves.families import Bezier, PiecewiseBezier
from planner.manoeuvres.frame import SLOT_HEADING_DEG, TaskFrame, canonical, reflects
from scenarios import load_mapping, plan_settings, plan_task
from scenarios.yard_transforms import mirrored, rotated, translated
from scenarios.yardgen import generate_yards, variant

LIBRARY = Path(__file__).resolve().parents[2] / "scenarios" / "library"
ANGLE_DEG = 37.3
SHIFT_M = (1234.5, -678.9)


def _mapping(name: str) -> dict[str, Any]:
    return yaml.safe_load((LIBRARY / f"{name}.yaml").read_text())


def _task(mapping: dict[str, Any]) -> Any:
    return plan_task(load_mapping(mapping, str(mapping.get("name", "case"))))


def _moved(mapping: dict[str, Any]) -> dict[str, Any]:
    """Translated far, then turned by an odd angle about the origin."""
    return rotated(translated(mapping, *SHIFT_M), ANGLE_DEG)


def _rigid(kind: str, mapping: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, float]:
    """The map p ↦ m·p + t of a transform of ``mapping``, and the heading's: θ ↦ a ± θ
    (returned as ``a``; ± the sign of det m), written out here, independent of the planner."""
    if kind == "mirror":
        phi = math.radians(mapping["slot"]["heading_deg"])
        m = np.array([[math.cos(2 * phi), math.sin(2 * phi)],
                      [math.sin(2 * phi), -math.cos(2 * phi)]])
        o = np.array([mapping["slot"]["x_m"], mapping["slot"]["y_m"]], dtype=float)
        return m, o - m @ o, 2 * phi
    a = math.radians(ANGLE_DEG)
    m = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return m, m @ np.asarray(SHIFT_M, dtype=float), a


def _assert_same_path(base: PlanResult, other: PlanResult, kind: str,
                      mapping: dict[str, Any], tol_m: float) -> float:
    """``other``'s legs are ``base``'s mapped by the transform; the largest position error."""
    m, t, a = _rigid(kind, mapping)
    sign = float(np.sign(np.linalg.det(m)))
    assert [leg.direction for leg in other.legs] == [leg.direction for leg in base.legs]
    worst = 0.0
    for lb, lo in zip(base.legs, other.legs, strict=True):
        sb, so = lb.samples, lo.samples
        assert so.s_m.shape == sb.s_m.shape
        xy = np.column_stack([sb.x_m, sb.y_m]) @ m.T + t
        err = np.hypot(xy[:, 0] - so.x_m, xy[:, 1] - so.y_m)
        worst = max(worst, float(err.max()))
        for key in ("tractor_heading_rad", "trailer_heading_rad"):
            want = a + sign * np.asarray(getattr(sb, key))
            diff = np.remainder(np.asarray(getattr(so, key)) - want + math.pi, 2 * math.pi)
            np.testing.assert_allclose(diff - math.pi, 0.0, atol=1e-6)
        np.testing.assert_allclose(so.curvature_per_m, sign * np.asarray(sb.curvature_per_m),
                                   atol=1e-6)
    assert worst <= tol_m, worst
    return worst


# ------------------------------------------------------------------ the frame (no solves)


def test_frame_maps_back_and_forth() -> None:
    frame = TaskFrame(math.radians(-123.7), True, np.array([-2234.5, 978.9]))
    p = np.array([[1.0, 2.0], [-30.0, 18.0], [0.0, 0.0]])
    np.testing.assert_allclose(frame.to_local(frame.to_world(p)), p, atol=1e-9)
    np.testing.assert_allclose(frame.matrix @ frame.matrix.T, np.eye(2), atol=1e-15)
    assert np.linalg.det(frame.matrix) < 0 and frame.sign == -1.0
    h = np.array([0.0, 1.0, -2.5])
    np.testing.assert_allclose(frame.heading_to_local(frame.heading_to_world(h)), h,
                               atol=1e-12)
    u = np.array([math.cos(1.0), math.sin(1.0)])  # a heading maps as its unit vector does
    hw = float(frame.heading_to_world(1.0))
    np.testing.assert_allclose([math.cos(hw), math.sin(hw)], frame.matrix @ u, atol=1e-12)
    arc = PiecewiseBezier([Bezier(np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 1.0], [14.0, 3.0]]))])
    mapped = frame.curve_to_world(arc)
    for u_ in (0.0, 0.3, 1.0):
        k = float(metrics.curvature(arc, u_))
        assert k > 0.0
        assert float(metrics.curvature(mapped, u_)) == pytest.approx(-k, rel=1e-9)


@pytest.mark.parametrize("kind", ["mirror", "translate", "rotate", "moved"])
def test_canonical_task_is_the_same_for_every_copy(kind: str) -> None:
    """A generated yard and its copies have one canonical task: start, yard (names and
    vertices), slot (exactly)."""
    for yard in generate_yards(6, seed=0):
        base, base_frame = canonical(_task(variant(yard, "base")))
        other, other_frame = canonical(_task(variant(yard, kind)))
        assert other_frame.reflect == (base_frame.reflect != (kind == "mirror"))
        assert other.slot == base.slot and base.slot is not None
        assert base.slot.heading_deg == SLOT_HEADING_DEG
        assert (base.slot.x_m, base.slot.y_m) == (0.0, 0.0)
        np.testing.assert_allclose(other.start_xy, base.start_xy, atol=1e-9)
        for key in ("start_heading_rad", "start_hitch_rad", "start_curvature"):
            assert getattr(other, key) == pytest.approx(getattr(base, key), abs=1e-12), key
        assert base.yard is not None and other.yard is not None
        if kind != "mirror":  # a mirror image numbers its stalls the other way round
            assert other.yard.names == base.yard.names
        for ob, oo in zip(base.yard.obstacles, other.yard.obstacles, strict=True):
            np.testing.assert_allclose(oo.polygon, ob.polygon, atol=1e-9)
        np.testing.assert_allclose(other.yard.boundary, base.yard.boundary, atol=1e-9)


def _symmetric(offset_m: float = 0.0) -> dict[str, Any]:
    """A yard symmetric about the slot's centre line (a post on it, ``offset_m`` aside),
    the start on the line heading along it towards the dock."""
    m = _mapping("dock-alley")
    m["name"] = "symmetric"
    m["start"] = {"x_m": 0.0, "y_m": 30.0, "heading_deg": -90.0, "hitch_deg": 0.0,
                  "steer_deg": 0.0}
    m["yard"] = copy.deepcopy(m["yard"])
    m["yard"]["apron_depth_m"] = 50.0
    m["yard"]["obstacles"] = [{"name": "post", "box": {"x_m": offset_m, "y_m": 46.0,
                                                       "heading_deg": 0.0, "length_m": 1.0,
                                                       "width_m": 1.0}}]
    return m


def test_the_tie_break_of_a_symmetric_yard() -> None:
    """Start on the centre line heading along it: a symmetric yard and its mirror image get
    the same canonical task; a post 5 cm aside decides the side, the mirror the other."""
    task, mirror = _task(_symmetric()), _task(mirrored(_symmetric()))
    assert not reflects(task) and not reflects(mirror)
    a, b = canonical(task)[0], canonical(mirror)[0]
    assert a.yard is not None and b.yard is not None
    np.testing.assert_allclose(a.start_xy, b.start_xy, atol=1e-9)
    for oa, ob in zip(a.yard.obstacles, b.yard.obstacles, strict=True):
        np.testing.assert_allclose(oa.polygon, ob.polygon, atol=1e-9)
    aside = _task(_symmetric(0.05))
    assert reflects(aside) != reflects(_task(mirrored(_symmetric(0.05))))
    turned = _task(rotated(_symmetric(0.05), ANGLE_DEG, (3.0, 4.0)))
    assert reflects(turned) == reflects(aside)


# ------------------------------------------------------------------ plans (a few solves)


@pytest.fixture(scope="module")
def held() -> Planner:
    mapping = _mapping("dock-alley")
    return Planner(plan_settings(load_mapping(mapping, "dock-alley")), reuse=False)


def _plan(held: Planner, mapping: dict[str, Any]) -> PlanResult:
    scenario = load_mapping(mapping, str(mapping.get("name", "case")))
    settings = plan_settings(scenario)
    planner = held if held.settings == settings else held.with_settings(settings)
    return planner.plan(plan_task(scenario))


@pytest.fixture(scope="module")
def dock_alley(held: Planner) -> PlanResult:
    return _plan(held, _mapping("dock-alley"))


@pytest.mark.parametrize("kind", ["mirror", "moved"])
def test_dock_alley_is_frame_free(held: Planner, dock_alley: PlanResult, kind: str) -> None:
    mapping = _mapping("dock-alley")
    base = dock_alley
    assert base.success, base.reason
    other = _plan(held, mirrored(mapping) if kind == "mirror" else _moved(mapping))
    assert other.status == base.status
    assert other.length_m == pytest.approx(base.length_m, rel=1e-6)
    assert other.clearance_m == pytest.approx(base.clearance_m, abs=1e-6)
    assert other.clearance_by_obstacle_m.keys() == base.clearance_by_obstacle_m.keys()
    assert other.max_hitch_deg == pytest.approx(base.max_hitch_deg, abs=1e-6)
    _assert_same_path(base, other, kind, mapping, 1e-6)


def test_a_generated_yard_is_frame_free(held: Planner) -> None:
    """A generated yard with neighbours and posts (``yardgen`` seed 0, yard 3) and its
    mirror image: the same verdict, legs and path, mapped."""
    yard = generate_yards(4, seed=0)[3]
    base = _plan(held, variant(yard, "base"))
    other = _plan(held, variant(yard, "mirror"))
    assert other.status == base.status and other.verdict == base.verdict
    assert base.success, base.reason
    assert other.length_m == pytest.approx(base.length_m, rel=1e-6)
    _assert_same_path(base, other, "mirror", variant(yard, "base"), 1e-6)
