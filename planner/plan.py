"""``plan(task, settings) -> PlanResult``: multi-start NLP, then an independent certificate.

Flow
----
1. Sanity of the task (start curvature within 1/R_min for g2, distinct start and goal).
2. The Dubins lower bound (over the allowed end headings) and the Dubins words from the
   start to the bound's end pose, shortest first: the seeds.
3. **hybrid / g2** (the default) goes through :mod:`planner.smooth_ocp`: the arc-length
   optimal-control problem (states x, y, θ, κ·R_min; input (dκ/ds)/σ_max; free length), built
   once, is solved from the first ``settings.starts`` Dubins words (smoothed at the sharpness
   limit; a failed start is retried by homotopy from a loose σ_max); the best two solutions
   become G2 chains of Hermite quintics fitted to them, which are certified (step 5). If the
   certificate fails on curvature or sharpness only, the OCP's bounds are tightened by the
   certified shortfall and it is re-solved warm (then the chain's pieces are shortened). If no
   chain passes, the remaining Dubins words are tried in order (a word may have no smooth
   neighbour, e.g. with a small σ_max the answer is a loop), and only then the 6-quintic NLP
   of step 4, seeded from the best OCP solution. Typical cost: 2 × ~15 ms of IPOPT, ~0.1 s of
   fitting and ~20 ms of certificates; the OCP lands within 0.02 % of the smooth optimum, and
   with a heading tolerance it finds the tolerance's own optimum (≤ the exact-heading one).
4. Every other model: each start is solved by the cached NLP
   (:func:`planner.problem.get_problem`): the shortest Dubins path fitted by the model, the
   next word, then seeded perturbations (``settings.seed``); g2 starts that fail are retried
   by homotopy from a loose sharpness bound.
5. The best solutions are verified with :mod:`planner.metrics` only (not the NLP's grid):
   certified radius over the whole curve, headings, end poses, joints, end curvature and
   certified sharpness (g2), and length >= the Dubins bound. If a certificate fails, the
   grid bound is tightened by the observed shortfall and the NLP re-solved, warm-started.
6. Infeasible outcomes are diagnosed with the same problem: the largest R the model can
   certify under the task's end conditions, and for the quadratic the geometry of its single
   free point, so the reason is a sentence, never a traceback.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from planner import metrics
from planner.curves import BSpline, PiecewiseBezier
from planner.dubins import DubinsPath, dubins_candidates, dubins_lower_bound
from planner.legs import Leg
from planner.problem import PlanningProblem, SolveOutcome, get_problem
from planner.settings import PlanSettings, PlanTask
from planner.smooth_ocp import OcpSolution, get_smooth_ocp, quintic_chain

__all__ = ["PlanError", "PlanResult", "plan", "plan_path"]

RADIUS_REL_TOL = 1e-4
"""Relative gap of the radius certificate (attained vs certified); the NLP plans this far
above R_min so that the certificate can prove R >= R_min exactly (no slack is accepted)."""
SHARPNESS_REL_TOL = 2e-3
"""Relative margin the re-solves keep below σ_max; the certificate must prove |dκ/ds| <= σ_max
exactly."""
_FINE_REL_TOL = 1e-8
"""Gap of the second, finer certificate run when the first cannot decide against the bound."""
_POS_TOL = 1e-6  # m, relative to max(1, chord)
_ANG_TOL = 1e-6  # rad
_TIGHTEN_ROUNDS = 4


class PlanError(RuntimeError):
    """Raised by :meth:`PlanResult.raise_for_status` when the plan did not succeed."""


@dataclass(frozen=True)
class PlanResult:
    """A planned path with its status and an independent verification.

    ``success`` is true only when every certificate passed; ``status`` is one of
    ``solved``, ``acceptable`` (IPOPT: Solved_To_Acceptable_Level, certificates passed),
    ``infeasible``, ``solver_failed``, ``verification_failed``, ``invalid_task``.
    """

    success: bool
    status: str
    return_status: str
    """IPOPT's return status of the run that produced ``curve`` (or ``"not_solved"``)."""
    reason: str
    """One sentence: what was achieved, or why not."""
    model: str
    continuity: str
    iterations: int
    """IPOPT iterations over all starts and re-solves."""
    solve_time_s: float
    """Wall time of the whole plan() call (s)."""
    curve: PiecewiseBezier | BSpline | None
    length_m: float
    min_radius_m: float
    """Certified lower bound on the radius over the whole curve (m)."""
    start_heading_deg: float
    end_heading_deg: float
    lower_bound_length_m: float
    """Dubins length over the allowed end headings: no path with R >= R_min is shorter."""
    length_ratio: float
    max_sharpness_per_m2: float
    """Certified upper bound on |dκ/ds| (1/m²)."""
    violations: dict[str, float] = field(default_factory=dict)
    """Worst violation per named group, computed from the curve by planner.metrics."""
    dubins_word: str = ""
    legs: tuple[Leg, ...] = ()
    """The manoeuvre in driving order (when the task has a vehicle and a slot; see
    :mod:`planner.legs`): for the paper manoeuvre the forward leg and the straight reverse."""
    clearance_m: float = math.inf
    """Certified minimum clearance over every leg's whole motion (m; inf: nothing to hit)."""
    clearance_by_obstacle_m: dict[str, float] = field(default_factory=dict)
    """Certified minimum clearance per obstacle name, ``"boundary"`` included (m)."""
    max_hitch_deg: float = math.nan
    """Certified bound on |ψ| over every leg (deg; NaN without legs)."""

    def raise_for_status(self) -> PlanResult:
        """Return ``self`` when successful, else raise :class:`PlanError` with the reason."""
        if not self.success:
            raise PlanError(f"{self.model}/{self.continuity}: {self.status}: {self.reason}")
        return self

    def to_json_dict(self) -> dict[str, Any]:
        """The issue's JSON summary (extra keys: return_status, reason, violations, ...)."""
        def num(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {
            "status": self.status,
            "success": self.success,
            "model": self.model,
            "continuity": self.continuity,
            "length_m": num(self.length_m),
            "min_radius_m": num(self.min_radius_m),
            "start_heading_deg": num(self.start_heading_deg),
            "end_heading_deg": num(self.end_heading_deg),
            "lower_bound_length_m": num(self.lower_bound_length_m),
            "length_ratio": num(self.length_ratio),
            "solve_time_s": self.solve_time_s,
            "iterations": self.iterations,
            "segments": _segments_json(self.curve),
            "return_status": self.return_status,
            "reason": self.reason,
            "max_sharpness_per_m2": num(self.max_sharpness_per_m2),
            "violations": {k: num(v) for k, v in self.violations.items()},
            "dubins_word": self.dubins_word,
            "legs": [{"direction": leg.direction, "length_m": float(leg.length_m),
                      "segments": _segments_json(leg.curve),
                      "samples": leg.samples.as_dict()} for leg in self.legs],
            "clearance_m": num(self.clearance_m),
            "clearance_by_obstacle_m": {k: num(v)
                                        for k, v in self.clearance_by_obstacle_m.items()},
            "max_hitch_deg": num(self.max_hitch_deg),
        }

    def sample(self, ds: float = 0.25) -> dict[str, np.ndarray]:
        """Arc-length samples for the tracker: ``s, x, y, heading`` (unwrapped), ``curvature``."""
        if self.curve is None:
            raise PlanError(f"no curve to sample ({self.status}: {self.reason})")
        return sample_curve(self.curve, ds)


def _segments_json(curve: PiecewiseBezier | BSpline | None) -> list[dict[str, Any]]:
    if curve is None:
        return []
    if isinstance(curve, BSpline):
        return [{"kind": "bspline", "degree": curve.degree,
                 "control_points": np.asarray(curve.control_points).tolist(),
                 "knots": curve.knots.tolist()}]
    return [{"kind": "bezier", "degree": s.degree,
             "control_points": np.asarray(s.control_points).tolist()} for s in curve.segments]


def sample_curve(curve: PiecewiseBezier | BSpline, ds: float = 0.25) -> dict[str, np.ndarray]:
    """Sample any numeric curve at arc-length spacing ``<= ds``."""
    if not ds > 0.0:
        raise ValueError(f"ds must be positive, got {ds}")
    pw = curve.to_bezier()
    k = pw.n_segments
    u = (np.arange(k)[:, None] + np.linspace(0.0, 1.0, 401)[None, :-1]).ravel()
    u = np.append(u, float(k))
    d1 = pw.derivative(u, 1)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    # Simpson on each pair of sub-intervals is plenty at 400 per piece for interpolation
    s_nodes = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
    s_nodes *= metrics.length(pw) / s_nodes[-1]
    n = max(2, math.ceil(s_nodes[-1] / ds) + 1)
    s = np.linspace(0.0, s_nodes[-1], n)
    us = np.interp(s, s_nodes, u)
    pts = pw.point(us)
    return {"s": s, "x": pts[:, 0], "y": pts[:, 1],
            "heading": np.unwrap(np.asarray(metrics.heading(pw, us))),
            "curvature": np.asarray(metrics.curvature(pw, us))}


# ------------------------------------------------------------------------ verification


@dataclass(frozen=True)
class _Check:
    violations: dict[str, float]
    failed: list[str]
    length: float
    radius: float
    rate: float
    start_deg: float
    end_deg: float


def _verify(curve: PiecewiseBezier | BSpline, task: PlanTask, continuity: str,
            sigma: float, lower_bound: float) -> _Check:
    """Independent check of ``curve`` against ``task`` with metrics only."""
    pw = curve.to_bezier()
    chord = max(1.0, math.dist(task.start_xy, task.goal_xy))
    v: dict[str, float] = {}
    tolerances: dict[str, float] = {}
    first = np.asarray(pw.segments[0].control_points)
    last = np.asarray(pw.segments[-1].control_points)
    v["start_pose"] = float(np.hypot(*(first[0] - task.start_xy)))
    v["end_pose"] = float(np.hypot(*(last[-1] - task.goal_xy)))
    tolerances["start_pose"] = tolerances["end_pose"] = _POS_TOL * chord
    sdeg, edeg = metrics.start_heading_deg(pw), metrics.end_heading_deg(pw)
    v["start_heading"] = abs(math.remainder(math.radians(sdeg) - task.start_heading_rad,
                                            2 * math.pi))
    v["end_heading"] = max(0.0, abs(math.remainder(math.radians(edeg) - task.goal_heading_rad,
                                                   2 * math.pi)) - task.heading_tolerance_rad)
    tolerances["start_heading"] = tolerances["end_heading"] = _ANG_TOL
    cert = _certified_radius(pw, task.min_radius_m)
    radius = 0.0 if cert.cusp else cert.lower_m
    v["curvature"] = max(0.0, task.min_radius_m - radius)
    tolerances["curvature"] = 0.0
    v["speed_floor"] = math.inf if cert.cusp else 0.0
    tolerances["speed_floor"] = 0.0
    if pw.n_segments > 1:
        v["joint_gaps"] = float(np.max(metrics.joint_gaps(pw)))
        v["g1_joints"] = float(np.max(metrics.joint_tangent_angles(pw)))
        tolerances["joint_gaps"] = _POS_TOL * chord
        tolerances["g1_joints"] = _ANG_TOL
    rate = math.nan
    if continuity == "g2":
        if pw.n_segments > 1:
            jumps = metrics.joint_curvature_jumps(pw)
            v["g2_joints"] = float(np.max(np.nan_to_num(jumps, nan=math.inf)))
            tolerances["g2_joints"] = 1e-6 / task.min_radius_m
        k0 = float(metrics.curvature(pw, 0.0))
        k1 = float(metrics.curvature(pw, float(pw.n_segments)))
        v["start_curvature"] = abs(k0 - task.start_curvature)
        v["end_curvature"] = abs(k1)
        tolerances["start_curvature"] = tolerances["end_curvature"] = 1e-6 / task.min_radius_m
        rate = _certified_rate(pw, sigma)
        v["sharpness"] = max(0.0, rate - sigma)
        tolerances["sharpness"] = 0.0
    length = metrics.length(pw)
    v["length_bound"] = max(0.0, lower_bound - length)
    tolerances["length_bound"] = 1e-6 * lower_bound
    failed = [k for k, val in v.items() if not val <= tolerances[k]]
    return _Check(v, failed, length, radius, rate, sdeg, edeg)


def _certified_radius(pw: PiecewiseBezier, r_min: float) -> metrics.CertifiedRadius:
    """The radius certificate, refined when its gap cannot decide against ``r_min``.

    The first certificate stops within ``RADIUS_REL_TOL`` of an attained radius; when R_min
    lies inside that gap a finer run decides whether the curve really meets it.
    """
    cert = metrics.certified_min_radius(pw, rel_tol=RADIUS_REL_TOL)
    if not cert.cusp and cert.lower_m < r_min <= cert.upper_m:
        fine = metrics.certified_min_radius(pw, rel_tol=_FINE_REL_TOL, at_least=r_min)
        if fine.lower_m > cert.lower_m:  # both are rigorous: keep the tighter
            cert = replace(cert, lower_m=fine.lower_m)
    return cert


def _certified_rate(pw: PiecewiseBezier, sigma: float) -> float:
    """Certified upper bound on |dκ/ds| (inf at a cusp), refined when it cannot decide."""
    cert = metrics.certified_max_curvature_rate(pw)
    if not cert.cusp and cert.lower_per_m2 <= sigma < cert.upper_per_m2:
        fine = metrics.certified_max_curvature_rate(pw, rel_tol=_FINE_REL_TOL, at_most=sigma)
        return min(cert.upper_per_m2, fine.upper_per_m2)  # both are rigorous
    return cert.upper_per_m2


# ------------------------------------------------------------------------ seeds


def _smoothed_reference(path: DubinsPath, kappa0: float, sigma: float,
                        n: int = 2001) -> tuple[Any, float]:
    """The Dubins curvature profile averaged over the ramp length |Δκ|/σ, integrated.

    A seed for the curvature-continuous model: it starts at ``kappa0``, ends straight and ramps
    between arcs roughly at the sharpness limit (it misses the goal by centimetres; the NLP
    closes that gap).
    """
    total = path.total_length
    s = np.linspace(0.0, total, n)
    edges = np.concatenate([[0.0], np.cumsum(path.lengths)])
    kap = np.array(path.curvatures)[np.clip(np.searchsorted(edges, s, side="right") - 1, 0, 2)]
    ds = s[1] - s[0]
    m = max(1, round((1.0 / path.radius) / sigma / ds))
    padded = np.concatenate([np.full(m, kappa0), kap, np.zeros(m)])
    smooth = np.convolve(padded, np.ones(m) / m, mode="same")[m:m + n]
    th = path.start_heading + np.concatenate(
        [[0.0], np.cumsum(0.5 * (smooth[1:] + smooth[:-1]) * ds)])
    x = path.start_xy[0] + np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(th[1:])
                                                                  + np.cos(th[:-1])) * ds)])
    y = path.start_xy[1] + np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(th[1:])
                                                                  + np.sin(th[:-1])) * ds)])

    def sample(si: float) -> tuple[float, float, float]:
        return (float(np.interp(si, s, x)), float(np.interp(si, s, y)),
                float(np.interp(si, s, th)))

    return sample, total


def _seed(prob: PlanningProblem, task: PlanTask, path: DubinsPath, sigma: float,
          p: np.ndarray, speed_floor: float) -> np.ndarray:
    if prob.model == "hybrid" and prob.g2:
        sample, total = _smoothed_reference(path, task.start_curvature, sigma)
        return prob.rough_guess(task, sample, total)
    x0 = prob.rough_guess(task, path.pose_at, path.total_length)
    s = prob.fit_u / prob.n_pieces * path.total_length
    targets = np.array([path.pose_at(float(si))[:2] for si in s])
    return prob.fit(targets, x0, p, task, speed_floor)


def _perturbations(prob: PlanningProblem, base: np.ndarray, count: int, seed: int,
                   scale_m: float, tol: float) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    size = {"leg": 0.03 * scale_m, "free": 0.03 * scale_m, "phi": 0.5 * tol,
            "unit": 0.1, "angle": 0.05}
    out = []
    for _ in range(count):
        x = base.copy()
        for v, sl in zip(prob.vars, prob.var_slices().values(), strict=True):
            x[sl] = x[sl] + rng.normal(0.0, size[v.kind], v.size)
            if v.kind == "leg":
                x[sl] = np.abs(x[sl])
        out.append(x)
    return out


# ------------------------------------------------------------------------ plan


def _succeed(task: PlanTask, settings: PlanSettings, return_status: str, curve: Any,
             check: _Check, lower: float, iterations: int, word: str, t0: float) -> PlanResult:
    """A verified plan: every number comes from the independent check, none from the NLP."""
    return PlanResult(
        success=True, status="solved" if return_status == "Solve_Succeeded" else "acceptable",
        return_status=return_status,
        reason=_success_reason(settings, check, lower, task.min_radius_m),
        model=settings.model, continuity=settings.continuity, iterations=iterations,
        solve_time_s=time.perf_counter() - t0, curve=curve, length_m=check.length,
        min_radius_m=check.radius, start_heading_deg=check.start_deg,
        end_heading_deg=check.end_deg, lower_bound_length_m=lower,
        length_ratio=check.length / lower, max_sharpness_per_m2=check.rate,
        violations=dict(check.violations), dubins_word=word,
    )


def _fail(task: PlanTask, settings: PlanSettings, status: str, reason: str, t0: float,
          lower: float = math.nan, return_status: str = "not_solved", iterations: int = 0,
          word: str = "", curve: Any = None, check: _Check | None = None) -> PlanResult:
    return PlanResult(
        success=False, status=status, return_status=return_status, reason=reason,
        model=settings.model, continuity=settings.continuity, iterations=iterations,
        solve_time_s=time.perf_counter() - t0, curve=curve,
        length_m=check.length if check else math.nan,
        min_radius_m=check.radius if check else math.nan,
        start_heading_deg=check.start_deg if check else math.nan,
        end_heading_deg=check.end_deg if check else math.nan,
        lower_bound_length_m=lower,
        length_ratio=(check.length / lower) if check and lower > 0 else math.nan,
        max_sharpness_per_m2=check.rate if check else math.nan,
        violations=dict(check.violations) if check else {}, dubins_word=word,
    )


_OCP_Z_MARGIN = 2e-4
"""The smooth OCP bounds κ·R_min by ``1 - _OCP_Z_MARGIN``: room for the quintic fit's error."""
_OCP_U_MARGIN = 1e-3
"""... and (dκ/ds)/σ_max by ``1 - _OCP_U_MARGIN``."""
_OCP_ROUNDS = 3


def _ocp_solve(task: PlanTask, settings: PlanSettings, path: DubinsPath, sigma: float,
               lower: float) -> tuple[OcpSolution, int]:
    """Solve the smooth OCP from a Dubins seed; on failure retry by sharpness homotopy."""
    ocp = get_smooth_ocp(max_iter=settings.max_iter, solver_options=settings.solver_options)
    sample, total = _smoothed_reference(path, task.start_curvature, sigma)
    w0 = ocp.initial_guess(sample, total, task, sigma)
    z_max, u_max = 1.0 - _OCP_Z_MARGIN, 1.0 - _OCP_U_MARGIN
    sol = ocp.solve(w0, task, settings.weights, sigma, z_max, u_max, lower * (1 - 1e-6))
    iterations = sol.iterations
    # a loose sharpness bound helps IPOPT converge, not a word that has no smooth neighbour
    # (near a discontinuity of the Dubins distance even σ_max × 10 stays infeasible)
    if not sol.solver_success and "Infeasible" not in sol.return_status:
        w = w0
        for factor in (4.0, 1.0):  # homotopy from a loose sharpness bound
            sol = ocp.solve(w, task, settings.weights, factor * sigma, z_max, u_max,
                            lower * (1 - 1e-6))
            iterations += sol.iterations
            w = sol.x
    return sol, iterations


def _plan_g2_hybrid(task: PlanTask, settings: PlanSettings, paths: list[DubinsPath],
                    lower: float, t0: float) -> tuple[PlanResult | None, OcpSolution | None, int]:
    """The default planner: smooth OCP from each Dubins seed, quintic chain, certificate.

    The first ``settings.starts`` Dubins words are solved and the best two solutions chained
    and certified; if none passes, the remaining words are tried in order of length (a word
    can be locally infeasible once the ramps take room: with a small σ_max the shortest
    Dubins word often has no smooth neighbour and the answer is a loop). Returns the result
    when a chain was certified, else ``None`` with the best OCP solution (the fallback NLP's
    seed) and the iterations spent.
    """
    sigma = settings.sharpness_per_m2
    r_min = task.min_radius_m
    ocp = get_smooth_ocp(max_iter=settings.max_iter, solver_options=settings.solver_options)
    iterations = 0
    best: OcpSolution | None = None

    def certify(sol: OcpSolution) -> PlanResult | None:
        nonlocal iterations
        z_max, u_max = 1.0 - _OCP_Z_MARGIN, 1.0 - _OCP_U_MARGIN
        cur = sol
        for round_ in range(_OCP_ROUNDS):
            curve = quintic_chain(cur, task, sigma, max_span=24 >> round_)
            check = _verify(curve, task, "g2", sigma, lower)
            if not check.failed:
                return _succeed(task, settings, cur.return_status, curve, check, lower,
                                iterations, paths[0].word, t0)
            if set(check.failed) - {"curvature", "sharpness"}:
                return None
            # widen the fit's margins: tighten the OCP's bounds by the certified shortfall
            if "curvature" in check.failed and check.radius > 0:
                z_max *= min(check.radius / r_min, 1.0) * (1.0 - _OCP_Z_MARGIN)
            if "sharpness" in check.failed and math.isfinite(check.rate):
                u_max *= min(sigma / check.rate, 1.0) * (1.0 - _OCP_U_MARGIN)
            nxt = ocp.solve(cur.x, task, settings.weights, sigma, z_max, u_max,
                            lower * (1 - 1e-6))
            iterations += nxt.iterations
            if not nxt.solver_success:
                return None
            cur = nxt
        return None

    def solve(path: DubinsPath) -> OcpSolution | None:
        nonlocal iterations, best
        sol, it = _ocp_solve(task, settings, path, sigma, lower)
        iterations += it
        if not sol.solver_success:
            return None
        if best is None or sol.objective < best.objective:
            best = sol
        return sol

    first = [s for s in (solve(p) for p in paths[: settings.starts]) if s is not None]
    for sol in sorted(first, key=lambda o: o.objective)[:2]:
        done = certify(sol)
        if done is not None:
            return done, best, iterations
    for path in paths[settings.starts:]:
        more = solve(path)
        if more is not None:
            done = certify(more)
            if done is not None:
                return done, best, iterations
    return None, best, iterations


def plan(task: PlanTask, settings: PlanSettings | None = None) -> PlanResult:
    """Plan ``task`` with ``settings``; never raises on a bad task.

    Without ``task.vehicle`` and ``task.slot`` this is the forward leg alone
    (:func:`plan_path`); with them the whole manoeuvre as legs, certified for the hitch limit
    and, in a yard, for clearance (:func:`planner.manoeuvre.plan_manoeuvre`).
    """
    if settings is not None and settings.manoeuvre == "alley-dock":
        from planner.alley import plan_alley  # the slot defines the end, not the goal

        return plan_alley(task, settings)
    if task.vehicle is None or task.slot is None:
        return plan_path(task, settings)
    from planner.manoeuvre import plan_manoeuvre  # it builds on plan_path

    return plan_manoeuvre(task, settings or PlanSettings())


def plan_path(task: PlanTask, settings: PlanSettings | None = None) -> PlanResult:
    """Plan the forward leg for ``task`` with ``settings``; never raises on a bad task.

    The problem is solved in a frame whose origin is the start (map or UTM coordinates would
    otherwise scale the NLP badly: curvature terms are differences of numbers ~1e6 apart),
    then the curve is moved back and certified again where it will be driven.

    Returns
    -------
    PlanResult
        ``success`` only if the independent certificates passed; otherwise ``status`` and
        ``reason`` say why (call :meth:`PlanResult.raise_for_status` to turn it into an error).
    """
    settings = settings or PlanSettings()
    t0 = time.perf_counter()
    offset = np.array(task.start_xy)
    if not offset.any():
        return _plan_at_origin(task, settings)
    local = replace(task, start_xy=(0.0, 0.0),
                    goal_xy=(task.goal_xy[0] - offset[0], task.goal_xy[1] - offset[1]))
    res = _plan_at_origin(local, settings)
    if res.curve is None:
        return replace(res, solve_time_s=time.perf_counter() - t0)
    curve = res.curve.translated(offset)
    check = _verify(curve, task, settings.continuity, settings.sharpness_per_m2,
                    res.lower_bound_length_m)
    status, success, reason = res.status, res.success, res.reason
    if success and check.failed:
        worst = ", ".join(f"{k} ({check.violations[k]:.3g})" for k in check.failed)
        status, success = "verification_failed", False
        reason = f"The plan failed its check once moved back to the task's frame: {worst}."
    return replace(res, success=success, status=status, reason=reason, curve=curve,
                   solve_time_s=time.perf_counter() - t0, length_m=check.length,
                   min_radius_m=check.radius, start_heading_deg=check.start_deg,
                   end_heading_deg=check.end_deg,
                   length_ratio=check.length / res.lower_bound_length_m,
                   max_sharpness_per_m2=check.rate if settings.continuity == "g2"
                   else res.max_sharpness_per_m2,
                   violations=dict(check.violations))


_ITERATION_LIMITS = ("Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded",
                     "Maximum_WallTime_Exceeded")


def _plan_at_origin(task: PlanTask, settings: PlanSettings) -> PlanResult:
    """:func:`plan` for a task in any frame (best conditioned with the start at the origin)."""
    t0 = time.perf_counter()
    g2 = settings.continuity == "g2"
    sigma = settings.sharpness_per_m2
    r_min = task.min_radius_m
    chord = math.dist(task.start_xy, task.goal_xy)
    if chord < 1e-6 * max(1.0, r_min):
        return _fail(task, settings, "invalid_task",
                     "The goal coincides with the start; there is no forward leg to plan.", t0)
    if g2 and abs(task.start_curvature) * r_min > 1.0 + 1e-12:
        return _fail(task, settings, "invalid_task",
                     f"The start curvature {task.start_curvature:.4g} 1/m (radius "
                     f"{1.0 / abs(task.start_curvature):.2f} m) is tighter than R_min = "
                     f"{r_min:g} m, so no curvature-continuous path can start there.", t0)

    if settings.model == "quadratic" and g2:  # structural: no NLP needed to know it
        return _fail(task, settings, "infeasible", _quadratic_geometry(task) or (
            "A quadratic Bezier's curvature never vanishes unless it is a straight line, so "
            "the g2 end curvature 0 cannot be met."), t0)

    bound = dubins_lower_bound(task.start_xy, task.start_heading_rad, task.goal_xy,
                               task.goal_heading_rad, task.heading_tolerance_rad, r_min)
    lower = bound.total_length
    word = bound.word
    cands = dubins_candidates(task.start_xy, task.start_heading_rad, task.goal_xy,
                              bound.end_pose()[2], r_min)
    paths = [bound, *[c for c in cands if c.word != bound.word]]
    ocp_seed: OcpSolution | None = None
    ocp_iterations = 0
    if settings.model == "hybrid" and g2:
        done, ocp_seed, ocp_iterations = _plan_g2_hybrid(task, settings, paths, lower, t0)
        if done is not None:
            return done
    prob = get_problem(settings.model, settings.continuity, settings.grid_per_segment,
                       settings.max_iter, settings.solver_options)
    vfloor = prob.default_speed_floor(task)
    r_nlp = r_min * (1.0 + 2.0 * RADIUS_REL_TOL)

    def params(radius: float, sig: float) -> np.ndarray:
        return prob.parameters(task, settings.weights, radius=radius, sigma=sig,
                               speed_floor=vfloor)

    p = params(r_nlp, sigma)
    # seeds: Dubins (best, next word at the exact goal heading), then perturbations; the g2
    # hybrid's fallback starts from the smooth OCP's solution when there is one
    seeds = [_seed(prob, task, path, sigma, p, vfloor) for path in paths[:2]][: settings.starts]
    if ocp_seed is not None:
        seeds = [prob.rough_guess(task, ocp_seed.pose_at, ocp_seed.length_m), *seeds[:1]]
    if settings.starts > len(seeds):
        seeds += _perturbations(prob, seeds[0], settings.starts - len(seeds), settings.seed,
                                lower, task.heading_tolerance_rad)

    iterations = ocp_iterations
    outcomes: list[tuple[SolveOutcome, np.ndarray]] = []
    for x0 in seeds:
        out = prob.solve(x0, p, task, vfloor)
        iterations += out.iterations
        if not out.solver_success and g2:
            xs = x0
            for factor in (4.0, 1.0):  # homotopy from a loose sharpness bound
                out = prob.solve(xs, params(r_nlp, factor * sigma), task, vfloor)
                iterations += out.iterations
                xs = out.x
        outcomes.append((out, p))

    good = sorted((o for o in outcomes if o[0].solver_success), key=lambda o: o[0].objective)
    last_check: _Check | None = None
    last_out: SolveOutcome | None = None
    last_curve: Any = None
    fine = get_problem(settings.model, settings.continuity, 2 * settings.grid_per_segment,
                       settings.max_iter, settings.solver_options)
    for out, pp in good[:3]:
        r_cur, s_cur = r_nlp, sigma
        cur = out
        solver = prob
        for round_ in range(_TIGHTEN_ROUNDS + 1):
            curve = solver.curve(cur.x, pp)
            check = _verify(curve, task, settings.continuity, sigma, lower)
            last_check, last_out, last_curve = check, cur, curve
            if not check.failed:
                loop = _loop_verdict(task, settings, check, lower, word)
                if loop:
                    return _fail(task, settings, "infeasible", loop, t0, lower,
                                 cur.return_status, iterations, word, curve, check)
                return _succeed(task, settings, cur.return_status, curve, check, lower,
                                iterations, word, t0)
            tighten = set(check.failed) & {"curvature", "sharpness"}
            if not tighten or set(check.failed) - {"curvature", "sharpness"}:
                break
            # first round: the same NLP on a grid twice as fine (same variables, warm start);
            # then shrink the grid bounds by the shortfall the certificate measured
            if round_ == 0:
                solver = fine
            else:
                if "curvature" in tighten and check.radius > 0:
                    r_cur *= (r_min / check.radius) * (1.0 + RADIUS_REL_TOL)
                if "sharpness" in tighten and math.isfinite(check.rate):
                    s_cur *= (sigma / check.rate) * (1.0 - 0.5 * SHARPNESS_REL_TOL)
            pp = params(r_cur, s_cur)
            cur = solver.solve(cur.x, pp, task, vfloor)
            iterations += cur.iterations
            if not cur.solver_success:
                break

    if last_check is not None and last_out is not None:
        worst = ", ".join(f"{k} ({last_check.violations[k]:.3g})" for k in last_check.failed)
        return _fail(task, settings, "verification_failed",
                     f"IPOPT converged but the independent check failed: {worst}.", t0, lower,
                     last_out.return_status, iterations, word, last_curve, last_check)

    statuses = sorted({o[0].return_status for o in outcomes})
    infeasible = any("Infeasible" in s for s in statuses)
    best = min(outcomes, key=lambda o: o[0].objective)[0]
    if not infeasible and set(statuses) & set(_ITERATION_LIMITS):
        # a limit stopped IPOPT: that says nothing about feasibility, so do not guess one
        return _fail(task, settings, "solver_failed",
                     f"IPOPT stopped at its limit before converging from every start "
                     f"({', '.join(statuses)}; planner.max_iter = {settings.max_iter}); raise "
                     f"the limit to let it finish.", t0, lower, best.return_status, iterations,
                     word)
    reason = _diagnose(prob, task, settings, seeds[0], vfloor, sigma)
    return _fail(task, settings, "infeasible" if infeasible or reason else "solver_failed",
                 reason or f"IPOPT failed from every start ({', '.join(statuses)}).", t0,
                 lower, best.return_status, iterations, word)


LOOP_RATIO = 1.005
"""In the loop regime a g1 plan must be within this factor of the Dubins bound."""


def _loop_verdict(task: PlanTask, settings: PlanSettings, c: _Check, lower: float,
                  word: str) -> str:
    """Why a certified g1 curve is not offered as the plan in the loop regime ('' if it is).

    When the shortest path is a loop (Dubins LRL/RLR) the fixed-piece g1 models can only
    approximate it far above the bound, and where they land depends on the frame; a
    certified but distant local optimum is therefore reported as the model's infeasibility.
    """
    if settings.continuity != "g1" or word not in ("LRL", "RLR") or (
            c.length <= LOOP_RATIO * lower):
        return ""
    return (f"The shortest path with R >= {task.min_radius_m:g} m is a loop ({word}, "
            f"{lower:.2f} m); the {settings.model} model ({settings.continuity}) cannot follow "
            f"it within {100 * (LOOP_RATIO - 1):.1f} % (its best certified curve is "
            f"{c.length:.2f} m, {c.length / lower:.3f}× the bound); continuity g2 plans "
            "loops.")


def _success_reason(settings: PlanSettings, c: _Check, lower: float, r_min: float) -> str:
    # bounds are rounded outwards, so the printed claim is as true as the certificate
    extra = (f", certified |dκ/ds| <= {math.ceil(c.rate * 1e4) / 1e4:.4f} 1/m²"
             if settings.continuity == "g2" else "")
    return (f"{settings.model}/{settings.continuity}: {c.length:.2f} m "
            f"({100 * (c.length / lower - 1):.2f} % above the Dubins bound {lower:.2f} m), "
            f"certified R >= {math.floor(c.radius * 1e3) / 1e3:.3f} m (R_min {r_min:g} m)"
            f"{extra}.")


def _diagnose(prob: PlanningProblem, task: PlanTask, settings: PlanSettings, x0: np.ndarray,
              vfloor: float, sigma: float) -> str:
    """Why no start succeeded: the geometry, then the largest radius the model can certify."""
    r_min = task.min_radius_m
    head = f"The {settings.model} model ({settings.continuity})"
    if settings.model == "quadratic":
        geo = _quadratic_geometry(task)
        if geo:
            return geo
    if settings.continuity == "g2" and settings.model == "quadratic":
        return (f"{head} cannot end straight: a quadratic Bezier's curvature never vanishes "
                "unless it is a straight line, so the g2 end curvature 0 is unmeetable.")
    # bisection on the radius bound (parameters only, the problem is reused)
    lo, hi = 0.0, r_min
    best_r = 0.0
    x = x0
    for _ in range(7):
        r_try = 0.5 * (lo + hi) if lo > 0 else r_min / 4.0
        p = prob.parameters(task, settings.weights, radius=r_try, sigma=sigma,
                            speed_floor=vfloor)
        out = prob.solve(x, p, task, vfloor)
        ok = False
        if out.solver_success:
            chk = _verify(prob.curve(out.x, p), task, settings.continuity, sigma, 0.0)
            ok = not (set(chk.failed) - {"curvature", "sharpness"})
            if ok:
                best_r = max(best_r, chk.radius)
                x = out.x
        if ok:
            lo = r_try
        else:
            hi = r_try
        if lo == 0.0 and not ok:
            break
    if best_r > 0.0:
        return (f"{head} cannot meet R >= {r_min:g} m with the required end poses and "
                f"headings: the largest radius it certifies under them is about {best_r:.2f} m.")
    return (f"{head} found no curve meeting the end poses and headings even with a relaxed "
            f"radius bound (R_min/4 = {r_min / 4:.2f} m).")


def _quadratic_geometry(task: PlanTask) -> str:
    """A quadratic's end tangents both pass through P1: where must P1 be, and what is its R?"""
    p0 = np.array(task.start_xy)
    pg = np.array(task.goal_xy)
    t0 = np.array([math.cos(task.start_heading_rad), math.sin(task.start_heading_rad)])
    tol = task.heading_tolerance_rad
    best_r, best_p1 = 0.0, None
    for phi in np.linspace(-tol, tol, 41) if tol > 0 else [0.0]:
        tg = np.array([math.cos(task.goal_heading_rad + phi),
                       math.sin(task.goal_heading_rad + phi)])
        m = np.column_stack([t0, tg])
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        a, b = np.linalg.solve(m, pg - p0)
        if a <= 0 or b <= 0:
            continue
        p1 = p0 + a * t0
        from planner.curves import Bezier

        r = metrics.certified_min_radius(Bezier(np.array([p0, p1, pg])), 1e-4).lower_m
        if r > best_r:
            best_r, best_p1 = r, p1
    if best_p1 is None:
        return ("A quadratic Bezier's two end tangents both pass through its one free point "
                "P1, so P1 must lie on the start ray and on the goal's approach line; here they "
                "do not meet ahead of the start and behind the goal: the headings contradict "
                "this model.")
    if best_r < task.min_radius_m * (1 - RADIUS_REL_TOL):
        return ("A quadratic Bezier's two end tangents both pass through its one free point "
                f"P1, so meeting both headings fixes P1 near ({best_p1[0]:.2f}, "
                f"{best_p1[1]:.2f}); that curve's certified radius is {best_r:.2f} m < R_min = "
                f"{task.min_radius_m:g} m: heading and radius constraints cannot both hold.")
    return ""
