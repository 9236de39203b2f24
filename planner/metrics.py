"""Numeric metrics of planar curves: length, curvature, headings, joints, certified bounds.

Every function takes any :class:`~planner.curves.Curve`.
Pointwise functions (``curvature``, ``heading``, ...) evaluate the curve in its *own*
parameter (the knot domain for a :class:`~planner.curves.BSpline`); whole-curve functions work
on the polynomial pieces of ``curve.to_bezier()``, and the ``at_u`` they report is that
piecewise parameter (segment ``i`` on ``[i, i + 1]``). Geometric values do not depend on the
parameterisation.

The certificates (:func:`certified_min_radius`, :func:`certified_max_curvature_rate`) are
rigorous: on each piece the curvature is ``N / D^{3/2}`` with polynomials
``N = x'y'' - y'x''`` and ``D = x'^2 + y'^2``, whose Bernstein coefficients are built exactly
(products and derivatives of Bernstein polynomials are again Bernstein polynomials). On any
parameter interval the Bernstein coefficients bound the polynomial (convex-hull property), so
``|N| <= max |coeffs(N)|`` and ``D >= min coeffs(D)``; de Casteljau subdivision tightens the
bounds until the upper bound is within ``rel_tol`` of a curvature actually attained.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import pairwise
from math import comb
from typing import Any

import numpy as np

from planner.curves import Curve, PiecewiseBezier, bernstein_matrix
from planner.geometry import curvature_terms

__all__ = [
    "CertifiedRadius",
    "CertifiedRate",
    "certified_max_curvature_rate",
    "certified_min_radius",
    "curvature",
    "curvature_rate",
    "end_heading_deg",
    "heading",
    "joint_curvature_jumps",
    "joint_gaps",
    "joint_tangent_angles",
    "length",
    "max_curvature_rate",
    "pieces",
    "radius",
    "sampled_min_radius",
    "start_heading_deg",
]


# --------------------------------------------------------------------------- helpers


def pieces(curve: Curve) -> list[np.ndarray]:
    """Numeric control points ``(n + 1, 2)`` of each polynomial piece of ``curve``."""
    if not isinstance(curve, Curve):
        raise TypeError(f"expected a Curve (planner.curves: point, derivative, to_bezier, "
                        f"length), got {type(curve).__name__}")
    pw = curve.to_bezier()
    if not isinstance(pw, PiecewiseBezier):
        raise TypeError("to_bezier() must return a PiecewiseBezier")
    if pw.is_symbolic:
        raise TypeError("metrics need numeric control points; evaluate the symbols first")
    return [np.asarray(s.control_points, dtype=float) for s in pw.segments]


def _hodograph(pts: np.ndarray) -> np.ndarray:
    n = pts.shape[0] - 1
    if n == 0:
        return np.zeros((1, 2))
    return n * np.diff(pts, axis=0)


@lru_cache(maxsize=64)
def _binomials(n: int) -> np.ndarray:
    return np.array([comb(n, q) for q in range(n + 1)], dtype=float)


def _bern_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact Bernstein coefficients of the product of two Bernstein polynomials.

    ``c_q = Σ_{i+j=q} C(m,i)·C(k,j)·a_i·b_j / C(m+k,q)``: a convolution of the binomially
    weighted coefficients (the rounding margin of the certificates covers any summation order).
    """
    m, k = a.size - 1, b.size - 1
    return np.convolve(_binomials(m) * a, _binomials(k) * b) / _binomials(m + k)


def _bern_derivative(c: np.ndarray) -> np.ndarray:
    m = c.size - 1
    if m == 0:
        return np.zeros(1)
    return m * np.diff(c)


def _bern_elevate(c: np.ndarray, degree: int) -> np.ndarray:
    """Elevate Bernstein coefficients to ``degree`` (exact, same polynomial)."""
    c = np.asarray(c, dtype=float)
    while c.size - 1 < degree:
        m = c.size - 1
        i = np.arange(1, m + 1) / (m + 1)
        c = np.concatenate([[c[0]], i * c[:-1] + (1 - i) * c[1:], [c[-1]]])
    return c


def _curvature_polys(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bernstein coefficients of ``N = x'y'' - y'x''`` and ``D = |r'|^2`` on ``t in [0, 1]``.

    Also returns their *magnitudes*: the same computation on absolute values, which bounds
    the floating-point rounding error of each coefficient (running error analysis).

    The analysis starts at the hodograph ``n·(P[i+1] - P[i])``: IEEE subtraction and scaling
    are correctly rounded, ``fl(a - b) = (a - b)(1 + δ)`` with ``|δ| <= eps/2``, so each
    hodograph coefficient is within ``eps·|h|`` of the exact one — an error relative to the
    *difference*, not to the coordinates. (Bounding it by ``|P[i+1]| + |P[i]|`` instead is
    also rigorous but inflates the margin by ``(coordinates / piece size)^k``: for a 1 m piece
    50 m from the origin the certified ``|dκ/ds|`` came out tens of times too large.) The
    control points themselves are exact: they *define* the certified curve.
    """
    n = pts.shape[0] - 1
    h1 = _hodograph(pts)
    h1m = np.abs(h1) if n >= 1 else np.zeros((1, 2))
    if h1.shape[0] > 1:
        h2 = _hodograph(h1)
        h2m = (n - 1) * (h1m[1:] + h1m[:-1])
    else:
        h2 = h2m = np.zeros((1, 2))
    num = _bern_product(h1[:, 0], h2[:, 1]) - _bern_product(h1[:, 1], h2[:, 0])
    num_m = _bern_product(h1m[:, 0], h2m[:, 1]) + _bern_product(h1m[:, 1], h2m[:, 0])
    den = _bern_product(h1[:, 0], h1[:, 0]) + _bern_product(h1[:, 1], h1[:, 1])
    den_m = _bern_product(h1m[:, 0], h1m[:, 0]) + _bern_product(h1m[:, 1], h1m[:, 1])
    return num, den, num_m, den_m


def _mag_derivative(c: np.ndarray) -> np.ndarray:
    m = c.size - 1
    return np.zeros(1) if m == 0 else m * (c[1:] + c[:-1])


# Rounding margin, in units of machine epsilon times a coefficient's magnitude: covers the
# coefficient construction (tens of operations) and up to 60 halvings (one rounding each).
_ROUNDING = 256.0 * np.finfo(float).eps


def _split_batch(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """De Casteljau at the midpoint of each row of Bernstein coefficients ``(B, m + 1)``."""
    m = c.shape[1] - 1
    left = np.empty_like(c)
    right = np.empty_like(c)
    work = c
    left[:, 0] = work[:, 0]
    right[:, m] = work[:, m]
    for r in range(1, m + 1):
        work = 0.5 * (work[:, :-1] + work[:, 1:])
        left[:, r] = work[:, 0]
        right[:, m - r] = work[:, -1]
    return left, right


@dataclass(frozen=True)
class _Bound:
    upper: float
    lower: float
    at_u: float
    cusp: bool


def _certify_ratio(
    num: list[np.ndarray],
    den: list[np.ndarray],
    num_err: np.ndarray,
    den_err: np.ndarray,
    exponent: float,
    rel_tol: float,
    abs_floor: float,
    max_levels: int = 60,
    max_live: int = 4096,
) -> _Bound:
    """Certified ``max |A(t)| / D(t)^exponent`` over all pieces (rows of ``num`` / ``den``).

    Breadth-first branch and bound, vectorised over all live intervals: on an interval,
    ``|A| <= max |coeffs(A)| + err_A`` and ``D >= min coeffs(D) - err_D`` (the ``err`` terms
    bound rounding). An interval whose upper bound is at most ``(1 + rel_tol)`` times the
    best value attained so far, or at most ``abs_floor`` (numerically straight), is retired
    and its bound kept; the others are halved. The result is the largest retired or live
    bound, so it is rigorous even if the tolerance is not met within the limits.
    """
    deg_a = max(a.size for a in num) - 1
    deg_d = max(d.size for d in den) - 1
    A = np.stack([_bern_elevate(a, deg_a) for a in num])
    D = np.stack([_bern_elevate(d, deg_d) for d in den])
    ea = np.asarray(num_err, dtype=float).copy()
    ed = np.asarray(den_err, dtype=float).copy()
    seg = np.arange(len(num), dtype=float)
    lo = np.zeros(len(num))
    width = np.ones(len(num))

    best, best_u = 0.0, float("nan")
    retired_upper = 0.0
    for level in range(max_levels + 1):
        # values at the interval ends (end coefficients are the polynomial's values there)
        for col, off in ((0, 0.0), (-1, 1.0)):
            dv = D[:, col]
            zero = dv <= ed
            if np.any(zero):  # the speed vanishes at a parameter value: a cusp
                i = int(np.argmax(zero))
                return _Bound(np.inf, np.inf, float(seg[i] + lo[i] + off * width[i]), True)
            val = np.abs(A[:, col]) / dv**exponent
            i = int(np.argmax(val))
            if val[i] > best:
                best, best_u = float(val[i]), float(seg[i] + lo[i] + off * width[i])
        dmin = D.min(axis=1) - ed
        amax = np.abs(A).max(axis=1) + ea
        pos = dmin > 0.0
        upper = np.full(dmin.shape, np.inf)
        upper[pos] = amax[pos] / dmin[pos] ** exponent
        done = (upper <= (1.0 + rel_tol) * best) | (upper <= abs_floor)
        if np.any(done):
            retired_upper = max(retired_upper, float(upper[done].max()))
        keep = ~done
        if not np.any(keep):
            return _Bound(max(retired_upper, best), best, best_u, False)
        A, D, ea, ed = A[keep], D[keep], ea[keep], ed[keep]
        seg, lo, width = seg[keep], lo[keep], width[keep]
        if level == max_levels or 2 * seg.size > max_live:
            break
        al, ar = _split_batch(A)
        dl, dr = _split_batch(D)
        A, D = np.concatenate([al, ar]), np.concatenate([dl, dr])
        ea, ed = np.concatenate([ea, ea]), np.concatenate([ed, ed])
        seg = np.concatenate([seg, seg])
        half = 0.5 * width
        lo = np.concatenate([lo, lo + half])
        width = np.concatenate([half, half])
    # Limits reached. If the speed bound still touches zero, treat it as a cusp (the curve is
    # undrivable there either way); otherwise return the rigorous, if looser, bound.
    dmin = D.min(axis=1) - ed
    if np.any(dmin <= 0.0):
        i = int(np.argmin(dmin))
        return _Bound(np.inf, np.inf, float(seg[i] + lo[i] + 0.5 * width[i]), True)
    upper_live = (np.abs(A).max(axis=1) + ea) / dmin**exponent
    return _Bound(max(retired_upper, float(upper_live.max())), best, best_u, False)


# Curvature below _STRAIGHT / (curve extent) counts as straight (radius above 1e9 extents):
# such intervals are retired with their bound instead of being refined for a relative gap.
_STRAIGHT = 1e-9


def _extent(ps: list[np.ndarray]) -> float:
    allp = np.vstack(ps)
    return max(float(np.ptp(allp, axis=0).max()), 1e-300)


def _check_tol(rel_tol: float) -> None:
    if not (np.isfinite(rel_tol) and 0.0 < rel_tol < 1.0):
        raise ValueError(f"rel_tol must lie in (0, 1), got {rel_tol}")


# --------------------------------------------------------------------------- certificates


@dataclass(frozen=True)
class CertifiedRadius:
    """Rigorous bounds on the minimum radius of curvature over the whole curve.

    Attributes
    ----------
    lower_m
        Certified lower bound: the radius is ``>= lower_m`` everywhere (``0`` when the
        curve has a cusp / zero speed). The bound includes a floating-point rounding margin,
        so a straight line gets a huge finite value (at least 1e9 times the curve's extent)
        rather than ``inf``.
    upper_m
        A radius actually attained (at ``at_u``), so the true minimum lies in
        ``[lower_m, upper_m]``; ``upper_m <= (1 + rel_tol) * lower_m`` unless the curve is
        numerically straight (then ``upper_m`` may be ``inf``).
    at_u
        Piecewise parameter (``to_bezier()`` convention) of the tightest point found, or of
        the cusp; ``nan`` for a straight line.
    cusp
        True when the speed ``|r'|`` vanishes somewhere: curvature is then unbounded or
        undefined and the curve cannot be driven.
    """

    lower_m: float
    upper_m: float
    at_u: float
    cusp: bool

    def __post_init__(self) -> None:
        if self.lower_m > self.upper_m:
            raise ValueError("lower_m must not exceed upper_m")


@dataclass(frozen=True)
class CertifiedRate:
    """Rigorous bounds on ``max |dκ/ds|`` over the whole curve (1/m²).

    ``upper_per_m2`` is a certified upper bound (``inf`` at a cusp), ``lower_per_m2`` a value
    actually attained at ``at_u``; ``cusp`` as in :class:`CertifiedRadius`.
    """

    upper_per_m2: float
    lower_per_m2: float
    at_u: float
    cusp: bool


def certified_min_radius(curve: Curve, rel_tol: float = 1e-3,
                         at_least: float | None = None) -> CertifiedRadius:
    """Certified minimum radius of curvature over the whole curve.

    Parameters
    ----------
    curve
        A :class:`~planner.curves.Curve` with numeric control points.
    rel_tol
        Relative gap allowed between the certified curvature upper bound and a curvature
        attained on the curve: ``upper_m <= (1 + rel_tol) * lower_m``.
    at_least
        Optional radius to decide: parts of the curve already proven to have radius
        ``>= at_least`` are not refined further, so a curve that runs along the bound is
        decided with a small ``rel_tol`` without subdividing every arc at the bound. Then
        ``lower_m >= at_least`` exactly when the proof succeeded (``lower_m`` may then be
        below the true minimum by more than ``rel_tol``, never above it).

    Returns
    -------
    CertifiedRadius
    """
    _check_tol(rel_tol)
    ps = pieces(curve)
    floor = _STRAIGHT / _extent(ps)
    if at_least is not None and at_least > 0.0:
        floor = max(floor, 1.0 / at_least)
    polys = [_curvature_polys(p) for p in ps]
    b = _certify_ratio(
        [q[0] for q in polys],
        [q[1] for q in polys],
        np.array([_ROUNDING * q[2].max() for q in polys]),
        np.array([_ROUNDING * q[3].max() for q in polys]),
        1.5,
        rel_tol,
        floor,
    )
    if b.cusp:
        return CertifiedRadius(0.0, 0.0, b.at_u, True)
    lower = np.inf if b.upper == 0.0 else 1.0 / b.upper
    upper = np.inf if b.lower == 0.0 else 1.0 / b.lower
    return CertifiedRadius(float(lower), float(upper), b.at_u, False)


def certified_max_curvature_rate(curve: Curve, rel_tol: float = 1e-3,
                                 at_most: float | None = None) -> CertifiedRate:
    """Certified upper bound on ``|dκ/ds| = |N'D - 1.5 N D'| / D^3`` over the whole curve.

    ``at_most``, like ``at_least`` of :func:`certified_min_radius`: parts proven to have
    ``|dκ/ds| <= at_most`` are not refined further, so ``upper_per_m2 <= at_most`` exactly
    when that bound is proven.
    """
    _check_tol(rel_tol)
    ps = pieces(curve)
    floor = _STRAIGHT / _extent(ps) ** 2
    if at_most is not None:
        floor = max(floor, at_most)
    nums, dens, num_err, den_err = [], [], [], []
    for p in ps:
        n, d, nm, dm = _curvature_polys(p)
        m = _bern_product(_bern_derivative(n), d) - 1.5 * _bern_product(n, _bern_derivative(d))
        mm = _bern_product(_mag_derivative(nm), dm) + 1.5 * _bern_product(nm, _mag_derivative(dm))
        nums.append(m)
        dens.append(d)
        num_err.append(_ROUNDING * mm.max())
        den_err.append(_ROUNDING * dm.max())
    b = _certify_ratio(
        nums, dens, np.array(num_err), np.array(den_err), 3.0, rel_tol, floor
    )
    if b.cusp:
        return CertifiedRate(np.inf, np.inf, b.at_u, True)
    return CertifiedRate(float(b.upper), float(b.lower), b.at_u, False)


# --------------------------------------------------------------------------- length

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _gl(hod: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """16-point Gauss–Legendre of the speed of hodograph ``hod`` on each ``[a_i, b_i]``."""
    half = 0.5 * (b - a)
    t = (0.5 * (a + b))[:, None] + half[:, None] * _GL_X[None, :]
    v = bernstein_matrix(hod.shape[0] - 1, t.reshape(-1)) @ hod
    speed = np.hypot(v[:, 0], v[:, 1]).reshape(t.shape)
    return half * (speed @ _GL_W)


def length(curve: Curve, rtol: float = 1e-9) -> float:
    """Arc length by adaptive Gauss–Legendre quadrature on each polynomial piece.

    An interval is accepted when the 16-point rule on it and on its two halves agree to
    ``rtol`` (relative); the speed is smooth on each piece except near a cusp, where the
    bisection refines locally.
    """
    if not (np.isfinite(rtol) and rtol > 0):
        raise ValueError(f"rtol must be positive, got {rtol}")
    total = 0.0
    for pts in pieces(curve):
        hod = _hodograph(pts)
        if not np.any(hod):
            continue
        a, b = np.zeros(1), np.ones(1)
        floor = 1e-15 * float(np.abs(hod).max())
        for level in range(50):
            m = 0.5 * (a + b)
            whole = _gl(hod, a, b)
            halves = _gl(hod, a, m) + _gl(hod, m, b)
            ok = np.abs(halves - whole) <= rtol * np.abs(halves) + floor * (b - a)
            if level == 49:
                ok[:] = True
            total += float(halves[ok].sum())
            a, b = np.concatenate([a[~ok], m[~ok]]), np.concatenate([m[~ok], b[~ok]])
            if a.size == 0:
                break
    return total


# --------------------------------------------------------------------------- pointwise


def _derivs(curve: Curve, u: Any, orders: tuple[int, ...]) -> list[np.ndarray]:
    ua = np.asarray(u, dtype=float)
    flat = ua.reshape(-1)
    return [np.atleast_2d(np.asarray(curve.derivative(flat, k), dtype=float)) for k in orders]


def _shape(values: np.ndarray, u: Any) -> Any:
    return float(values[0]) if np.ndim(u) == 0 else values


def curvature(curve: Curve, u: Any) -> Any:
    """Signed curvature (1/m, positive turning left) at ``u`` (the curve's own parameter)."""
    d1, d2 = _derivs(curve, u, (1, 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        k = curvature_terms(d1[:, 0], d1[:, 1], d2[:, 0], d2[:, 1]).kappa
    return _shape(k, u)


def radius(curve: Curve, u: Any) -> Any:
    """Radius of curvature ``1 / |κ|`` (m; ``inf`` where the curve is straight)."""
    k = np.abs(np.asarray(curvature(curve, u), dtype=float))
    with np.errstate(divide="ignore"):
        r = 1.0 / k
    return float(r) if np.ndim(u) == 0 else r


def heading(curve: Curve, u: Any) -> Any:
    """Tangent direction ``atan2(y', x')`` in radians at ``u``."""
    (d1,) = _derivs(curve, u, (1,))
    return _shape(np.arctan2(d1[:, 1], d1[:, 0]), u)


def curvature_rate(curve: Curve, u: Any) -> Any:
    """Signed ``dκ/ds`` (1/m²) at ``u``."""
    d1, d2, d3 = _derivs(curve, u, (1, 2, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = curvature_terms(d1[:, 0], d1[:, 1], d2[:, 0], d2[:, 1], d3[:, 0],
                               d3[:, 1]).rate
    return _shape(rate, u)


def _samples(curve: Curve, per_segment: int) -> tuple[PiecewiseBezier, np.ndarray]:
    pw = curve.to_bezier()
    k = pw.n_segments
    u = (np.arange(k)[:, None] + np.linspace(0.0, 1.0, per_segment)[None, :]).reshape(-1)
    return pw, u


def max_curvature_rate(curve: Curve, samples_per_segment: int = 2001) -> float:
    """Dense-sampled estimate of ``max |dκ/ds|`` (a lower estimate; see the certificate)."""
    pw, u = _samples(curve, samples_per_segment)
    return float(np.nanmax(np.abs(curvature_rate(pw, u))))


def sampled_min_radius(curve: Curve, samples_per_segment: int = 2001) -> float:
    """Dense-sampled minimum radius (an upper estimate of the true minimum)."""
    pw, u = _samples(curve, samples_per_segment)
    return float(np.nanmin(radius(pw, u)))


def _end_direction(pts: np.ndarray, at_start: bool) -> np.ndarray:
    """Tangent direction at a Bezier end: towards the first control point that differs."""
    seq = pts if at_start else pts[::-1]
    for q in seq[1:]:
        v = q - seq[0]
        if np.hypot(*v) > 1e-12 * max(1.0, float(np.abs(pts).max())):
            return v if at_start else -v
    raise ValueError("degenerate curve: all control points coincide, heading undefined")


def start_heading_deg(curve: Curve) -> float:
    """Heading at the start of the curve, degrees in ``(-180, 180]``."""
    v = _end_direction(pieces(curve)[0], True)
    return float(np.degrees(np.arctan2(v[1], v[0])))


def end_heading_deg(curve: Curve) -> float:
    """Heading at the end of the curve, degrees in ``(-180, 180]``."""
    v = _end_direction(pieces(curve)[-1], False)
    return float(np.degrees(np.arctan2(v[1], v[0])))


# --------------------------------------------------------------------------- joints


def _signed_end_curvature(pts: np.ndarray, at_start: bool) -> float:
    n, d, _, _ = _curvature_polys(pts)
    i = 0 if at_start else -1
    if d[i] <= 0.0:
        return float("nan")
    return float(n[i] / d[i] ** 1.5)


def joint_gaps(curve: Curve) -> np.ndarray:
    """Distance (m) between the end of each piece and the start of the next (C0 check)."""
    ps = pieces(curve)
    return np.array([np.hypot(*(b[0] - a[-1])) for a, b in pairwise(ps)])


def joint_curvature_jumps(curve: Curve) -> np.ndarray:
    """``|Δκ|`` (1/m) at each joint; ``nan`` where a side has zero speed."""
    ps = pieces(curve)
    return np.array(
        [
            abs(_signed_end_curvature(b, True) - _signed_end_curvature(a, False))
            for a, b in pairwise(ps)
        ]
    )


def joint_tangent_angles(curve: Curve) -> np.ndarray:
    """Angle (rad, in ``[0, π]``) between the tangents either side of each joint (G1 check)."""
    ps = pieces(curve)
    out = []
    for a, b in pairwise(ps):
        ta, tb = _end_direction(a, False), _end_direction(b, True)
        c = np.arctan2(ta[0] * tb[1] - ta[1] * tb[0], ta @ tb)
        out.append(abs(float(c)))
    return np.array(out)
