"""Curve families: numeric and symbolic evaluation agree, conversions are exact."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import pytest

from planner.curves import (
    Bezier,
    BSpline,
    PiecewiseBezier,
    bernstein_matrix,
    hybrid_paper,
    interpolating_cubic_bspline,
)

CUBIC = np.array([[-10.0, 10.0], [5.0, 10.0], [0.0, 35.0], [0.0, 50.0]])
QUAD = np.array([[-10.0, 10.0], [0.0, 20.0], [0.0, 50.0]])
SCHEME2 = np.array([[-10, 10], [-7, 14], [1, 28], [3, 42], [0, 50]], dtype=float)


def _sym_eval(expr: ca.SX, sym: ca.SX, value: np.ndarray) -> np.ndarray:
    return np.array(ca.Function("f", [sym], [expr])(value))


# --------------------------------------------------------------------------- Bezier


def test_bezier_matches_paper_equations() -> None:
    """Eqs. 8 and 10 of the paper, written out."""
    t = np.linspace(0.0, 1.0, 7)
    p0, p1, p2, p3 = CUBIC
    tt = t[:, None]
    r = (1 - tt) ** 3 * p0 + 3 * (1 - tt) ** 2 * tt * p1 + 3 * (1 - tt) * tt**2 * p2 + tt**3 * p3
    dr = 3 * (1 - tt) ** 2 * (p1 - p0) + 6 * (1 - tt) * tt * (p2 - p1) + 3 * tt**2 * (p3 - p2)
    ddr = 6 * (1 - tt) * (p2 - 2 * p1 + p0) + 6 * tt * (p3 - 2 * p2 + p1)
    b = Bezier(CUBIC)
    assert b.degree == 3 and not b.is_symbolic
    np.testing.assert_allclose(b.point(t), r, atol=1e-12)
    np.testing.assert_allclose(b.derivative(t), dr, atol=1e-12)
    np.testing.assert_allclose(b.derivative(t, 2), ddr, atol=1e-12)
    np.testing.assert_allclose(b.derivative(t, 4), 0.0)


def test_bezier_shapes() -> None:
    b = Bezier(QUAD)
    assert b.point(0.3).shape == (2,)
    assert b.point(np.array([0.3])).shape == (1, 2)
    assert b.derivative(np.linspace(0, 1, 5), 2).shape == (5, 2)
    np.testing.assert_allclose(b.point(0.0), QUAD[0])
    np.testing.assert_allclose(b.point(1.0), QUAD[-1])


def test_bernstein_partition_of_unity() -> None:
    t = np.linspace(0.0, 1.0, 11)
    for n in range(8):
        np.testing.assert_allclose(bernstein_matrix(n, t).sum(axis=1), 1.0)


def test_hodograph_split_elevate() -> None:
    b = Bezier(CUBIC)
    t = np.linspace(0.0, 1.0, 9)
    h = b.hodograph()
    assert h.degree == 2
    np.testing.assert_allclose(h.point(t), b.derivative(t))
    e = b.elevate()
    assert e.degree == 4
    np.testing.assert_allclose(e.point(t), b.point(t), atol=1e-12)
    left, right = b.split(0.3)
    np.testing.assert_allclose(left.point(t), b.point(0.3 * t), atol=1e-12)
    np.testing.assert_allclose(right.point(t), b.point(0.3 + 0.7 * t), atol=1e-12)


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_bezier_symbolic_matches_numeric(kind: Any) -> None:
    P = kind.sym("P", 4, 2)
    b = Bezier(P)
    assert b.is_symbolic
    for t in (0.0, 0.37, 1.0):
        for order in (0, 1, 2):
            expr = b.derivative(t, order)
            assert expr.shape == (1, 2)
            np.testing.assert_allclose(
                _sym_eval(expr, P, CUBIC).ravel(), Bezier(CUBIC).derivative(t, order), atol=1e-12
            )
    hod = b.hodograph().control_points
    np.testing.assert_allclose(_sym_eval(hod, P, CUBIC), Bezier(CUBIC).hodograph().control_points)
    el = b.elevate().control_points
    np.testing.assert_allclose(_sym_eval(el, P, CUBIC), Bezier(CUBIC).elevate().control_points)


def test_bezier_symbolic_parameter() -> None:
    t = ca.SX.sym("t")
    expr = Bezier(CUBIC).derivative(t, 1)
    np.testing.assert_allclose(
        _sym_eval(expr, t, np.array(0.42)).ravel(), Bezier(CUBIC).derivative(0.42), atol=1e-12
    )


def test_bezier_dm_is_numeric() -> None:
    b = Bezier(ca.DM(CUBIC))
    assert not b.is_symbolic
    np.testing.assert_allclose(b.point(0.5), Bezier(CUBIC).point(0.5))


@pytest.mark.parametrize(
    ("pts", "match"),
    [
        (np.zeros((3, 3)), r"shape \(k, 2\)"),
        (np.zeros(4), r"shape \(k, 2\)"),
        ([[0.0, np.nan], [1.0, 1.0]], "finite"),
    ],
)
def test_bezier_rejects_bad_points(pts: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Bezier(pts)


def test_bezier_error_paths() -> None:
    with pytest.raises(ValueError, match="no hodograph"):
        Bezier([[1.0, 2.0]]).hodograph()
    with pytest.raises(ValueError, match="split parameter"):
        Bezier(CUBIC).split(1.5)
    with pytest.raises(ValueError, match="order must be >= 0"):
        Bezier(CUBIC).derivative(0.5, -1)
    with pytest.raises(TypeError, match="numeric"):
        Bezier(ca.SX.sym("P", 3, 2)).split(0.5)
    with pytest.raises(ValueError, match="1-D"):
        Bezier(CUBIC).point(np.zeros((2, 2)))


# --------------------------------------------------------------------------- piecewise


def test_piecewise_global_parameter_and_joints() -> None:
    a, b = Bezier(CUBIC).split(0.4)
    pw = PiecewiseBezier([a, b])
    assert pw.n_segments == 2 and pw.domain == (0.0, 2.0) and pw.to_bezier() is pw
    np.testing.assert_allclose(pw.joints, [Bezier(CUBIC).point(0.4)], atol=1e-12)
    u = np.linspace(0.0, 2.0, 21)
    local = np.where(u <= 1.0, 0.4 * u, 0.4 + 0.6 * (u - 1.0))
    np.testing.assert_allclose(pw.point(u), Bezier(CUBIC).point(local), atol=1e-12)
    np.testing.assert_allclose(pw.point(1.5), b.point(0.5))
    np.testing.assert_allclose(pw.derivative(0.5, 2), a.derivative(0.5, 2))


def test_piecewise_symbolic() -> None:
    P = ca.SX.sym("P", 3, 2)
    pw = PiecewiseBezier([Bezier(P), Bezier(QUAD)])
    assert pw.is_symbolic
    np.testing.assert_allclose(_sym_eval(pw.point(0.5), P, QUAD).ravel(), Bezier(QUAD).point(0.5))
    assert pw.joints.shape == (1, 2)
    with pytest.raises(TypeError, match="symbolic u"):
        pw.point(ca.SX.sym("u"))
    with pytest.raises(TypeError, match="scalar u"):
        pw.point(np.array([0.1, 0.2]))


def test_piecewise_errors() -> None:
    with pytest.raises(ValueError, match="at least one segment"):
        PiecewiseBezier([])
    with pytest.raises(TypeError, match="expected Bezier"):
        PiecewiseBezier([CUBIC])  # type: ignore[list-item]


def test_bezier_to_bezier() -> None:
    pw = Bezier(CUBIC).to_bezier()
    assert isinstance(pw, PiecewiseBezier) and pw.n_segments == 1


# --------------------------------------------------------------------------- B-splines


def _spline() -> BSpline:
    ctrl = np.array([[0, 0], [1, 2], [3, 3], [4, 1], [6, 0], [7, 2], [8, 4]], dtype=float)
    knots = np.array([0, 0, 0, 0, 0.2, 0.5, 0.5, 1, 1, 1, 1])
    return BSpline(ctrl, knots, 3)


def test_bspline_basis_partition_and_de_boor() -> None:
    s = _spline()
    u = np.linspace(0.0, 1.0, 41)
    a = s.basis_matrix(u)
    np.testing.assert_allclose(a.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(a >= -1e-15)
    np.testing.assert_allclose(s.point(u), a @ s.control_points, atol=1e-12)
    np.testing.assert_allclose(s.point(0.0), s.control_points[0])
    np.testing.assert_allclose(s.point(1.0), s.control_points[-1])


def test_bspline_derivative_matches_finite_difference() -> None:
    s = _spline()
    u = np.array([0.1, 0.3, 0.7, 0.9])
    h = 1e-6
    fd = (s.point(u + h) - s.point(u - h)) / (2 * h)
    np.testing.assert_allclose(s.derivative(u), fd, rtol=1e-6, atol=1e-6)
    fd2 = (s.derivative(u + h) - s.derivative(u - h)) / (2 * h)
    np.testing.assert_allclose(s.derivative(u, 2), fd2, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(s.basis_matrix(u, 2) @ s.control_points, s.derivative(u, 2))


def test_bspline_to_bezier_is_exact() -> None:
    s = _spline()
    pw = s.to_bezier()
    bp = s.breakpoints
    assert pw.n_segments == bp.size - 1 == 3
    t = np.linspace(0.0, 1.0, 11)
    for i, seg in enumerate(pw.segments):
        u = bp[i] + t * (bp[i + 1] - bp[i])
        np.testing.assert_allclose(seg.point(t), s.point(u), atol=1e-12)
        # derivatives scale with the knot-interval length
        np.testing.assert_allclose(
            seg.derivative(t), s.derivative(u) * (bp[i + 1] - bp[i]), atol=1e-10
        )


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_bspline_symbolic_to_bezier(kind: Any) -> None:
    s = _spline()
    P = kind.sym("P", s.n_control_points, 2)
    sym = BSpline(P, s.knots, 3)
    pw_sym = sym.to_bezier()
    pw = s.to_bezier()
    for a, b in zip(pw_sym.segments, pw.segments, strict=True):
        np.testing.assert_allclose(
            _sym_eval(a.control_points, P, s.control_points), b.control_points, atol=1e-12
        )
    np.testing.assert_allclose(
        _sym_eval(sym.point(0.3), P, s.control_points).ravel(), s.point(0.3), atol=1e-12
    )


@pytest.mark.parametrize(
    ("knots", "match"),
    [
        ([0, 0, 0, 0, 1, 1, 1], "needs 8 knots"),
        ([0, 0, 0, 0.5, 1, 1, 1, 1], "clamped"),
        ([0, 0, 0, 0, 1, 0.5, 1, 1], "non-decreasing|clamped"),
    ],
)
def test_bspline_rejects_bad_knots(knots: list[float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        BSpline(np.zeros((4, 2)), knots, 3)


def test_bspline_error_paths() -> None:
    with pytest.raises(ValueError, match="needs >= 4 control points"):
        BSpline(np.zeros((3, 2)), [0, 0, 0, 0, 1, 1, 1], 3)
    with pytest.raises(ValueError, match="multiplicity"):
        BSpline(np.zeros((8, 2)), [0, 0, 0, 0, 0.5, 0.5, 0.5, 0.5, 1, 1, 1, 1], 3)
    with pytest.raises(ValueError, match="outside the B-spline domain"):
        _spline().point(1.5)
    with pytest.raises(TypeError, match="numeric u"):
        _spline().point(ca.SX.sym("u"))


# --------------------------------------------------------------------------- interpolation


@pytest.mark.parametrize("param", ["chord", "uniform", "centripetal"])
@pytest.mark.parametrize("end", ["not-a-knot", "natural"])
def test_interpolation_passes_through_data(param: str, end: str) -> None:
    s = interpolating_cubic_bspline(SCHEME2, param, end)  # type: ignore[arg-type]
    step = np.linalg.norm(np.diff(SCHEME2, axis=0), axis=1)
    w = {"chord": step, "centripetal": np.sqrt(step), "uniform": np.ones_like(step)}[param]
    u = np.concatenate([[0.0], np.cumsum(w)]) / w.sum()
    np.testing.assert_allclose(s.point(u), SCHEME2, atol=1e-10)
    if end == "natural":
        np.testing.assert_allclose(s.derivative(np.array([0.0, 1.0]), 2), 0.0, atol=1e-9)


def test_not_a_knot_four_points_is_one_cubic() -> None:
    data = SCHEME2[:4]
    s = interpolating_cubic_bspline(data)
    assert s.to_bezier().n_segments == 1


def test_not_a_knot_matches_scipy() -> None:
    interpolate = pytest.importorskip("scipy.interpolate")
    step = np.linalg.norm(np.diff(SCHEME2, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(step)]) / step.sum()
    ref = interpolate.make_interp_spline(u, SCHEME2, k=3)  # not-a-knot by default
    s = interpolating_cubic_bspline(SCHEME2)
    uu = np.linspace(0.0, 1.0, 51)
    np.testing.assert_allclose(s.point(uu), ref(uu), atol=1e-10)


def test_interpolation_errors() -> None:
    with pytest.raises(ValueError, match="allowed: chord, uniform, centripetal"):
        interpolating_cubic_bspline(SCHEME2, "arc")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="allowed: not-a-knot, natural"):
        interpolating_cubic_bspline(SCHEME2, end_condition="clamped")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=">= 4 data points"):
        interpolating_cubic_bspline(SCHEME2[:3])
    with pytest.raises(ValueError, match="distinct"):
        interpolating_cubic_bspline(np.vstack([SCHEME2[:2], SCHEME2[1:]]))
    with pytest.raises(TypeError, match="numeric"):
        interpolating_cubic_bspline(ca.SX.sym("D", 5, 2))


# --------------------------------------------------------------------------- hybrid

HYB = {
    "P0": (-10, 10),
    "C1": (-4.5, 10),
    "C2": (0.5, 12.5),
    "J1": (3.5, 17),
    "J2": (5.5, 32.5),
    "C4": (0, 40.5),
    "P3": (0, 50),
}


def test_hybrid_paper_joints_are_tangent_continuous() -> None:
    h = hybrid_paper(*HYB.values())
    assert [s.degree for s in h.segments] == [3, 2, 3]
    j1, j2 = np.asarray(HYB["J1"], float), np.asarray(HYB["J2"], float)
    cm = h.segments[1].control_points[1]
    np.testing.assert_allclose(cm, 1.5 * (j1 - np.asarray(HYB["C2"])) + j1)  # eq. 14
    np.testing.assert_allclose(h.segments[2].control_points[1], 2 / 3 * (j2 - cm) + j2)  # eq. 15
    for u in (1.0, 2.0):
        left = h.segments[int(u) - 1].derivative(1.0)
        right = h.segments[int(u)].derivative(0.0)
        np.testing.assert_allclose(left, right, atol=1e-12)  # same derivative: C1, hence G1
    np.testing.assert_allclose(h.joints, [j1, j2])


def test_hybrid_paper_symbolic() -> None:
    z = ca.SX.sym("z", 2)
    args: dict[str, Any] = dict(HYB)
    args["J1"] = z.T
    h = hybrid_paper(*args.values())
    ref = hybrid_paper(*HYB.values())
    for a, b in zip(h.segments, ref.segments, strict=True):
        np.testing.assert_allclose(
            _sym_eval(a.control_points, z, np.array(HYB["J1"], float)), b.control_points, atol=1e-12
        )
