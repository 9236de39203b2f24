"""The alley dock: forward past the stall to a cusp the optimiser chooses, then reverse into it.

``plan(task, settings)`` with ``settings.manoeuvre == "alley-dock"`` comes here. The slot
defines the end (``task.goal_*`` is not used): the trailer axle on the slot's centre line at
the stop position (rear edge ``task.stop_margin_m`` before the back wall), the trailer heading
the slot's, |ψ| <= ``settings.end_hitch_deg``. The start is ``task.start_*`` at rest.

Flow (:func:`plan_alley`):

1. In a frame with the start at the origin, a geometric seed: the way out of the slot driven
   forward (straight, an arc at R_min, a line), reversed, for the reverse leg; the Dubins path
   from the start to where it ends for the forward leg.
2. The two-leg OCP (:mod:`planner.alley_ocp`) with the pieces (obstacles, boundary edges) that
   the seed's bodies come within :data:`PRUNE_M` of, keeping ``clearance + margin``.
3. Each leg's OCP nodes become a G2 chain of Hermite quintics
   (:func:`planner.smooth_ocp.quintic_chain`, the project's g2 family) for the tractor rear
   axle in its direction of travel; each chain is certified with :mod:`planner.metrics`
   (radius >= R_min, |dκ/ds| <= that leg's sharpness, G2 joints, the ends); the trailer is
   integrated along both chains by the shared hitch ODE (:func:`planner.legs.trace_leg`;
   the forward leg's integration error is carried into the reverse leg, where it may grow by
   e^(Λ·L), Λ = (1 + |a|·K)/L1 the ODE's Lipschitz constant) and the whole manoeuvre is
   certified for the hitch limit and the yard's clearance
   (:func:`planner.manoeuvre.certify_legs`, i.e. :mod:`vehicle.clearance`), and the end state
   is checked against the slot.
4. A shortfall tightens (margin raised by the clearance shortfall, blocking pieces added,
   curvature/sharpness margins shrunk) and re-solves warm, a few rounds. What still fails is
   ``infeasible`` (or ``solver_failed``) with the reason, never a silent success.

Why one OCP over both legs: the cusp pose is the decision that matters (where to stop, how
far the tractor has swung away, the trailer's angle there), and it is only good in view of
the reverse leg, so both legs and the cusp are solved together; the objective is the total
length plus the open-plane OCP's small ``∫(dκ/ds)² ds`` term. Boundary edges that support
the drivable area (the apron's wall and sides, the slot's back) are fixed half-planes, exact
there and cheaper than separating lines; the other edges (the dock face beside the stall row)
are segments with separating lines.

``PlanResult`` of an alley dock: ``legs`` (forward, reverse; :class:`planner.legs.Leg`),
``curve`` the forward leg's chain, ``length_m`` the *total* of both legs,
``min_radius_m``/``max_sharpness_per_m2`` the certified worst over both legs, ``violations``
per leg (``forward.*``, ``reverse.*``) plus ``cusp_steering`` (the jump of κ0 at the cusp),
``end_position``, ``end_trailer_heading``, ``end_hitch``; ``lower_bound_length_m`` and
``length_ratio`` are NaN (no Dubins bound for a manoeuvre with a cusp).

Only the one-cusp manoeuvre (two legs) is implemented; ``max_legs > 2`` is accepted but a
failed one-cusp plan is reported as such (pull-ups are not tried).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from planner import metrics
from planner.alley_ocp import AlleyOcp, AlleySolution, node_states
from planner.curves import PiecewiseBezier
from planner.dubins import dubins_shortest
from planner.legs import LegTrace, trace_leg
from planner.manoeuvre import ManoeuvreCertificate, certify_legs
from planner.pieces import Piece, body_corners, bucket, near, padded
from planner.result import PlanResult, PlanStatus
from planner.settings import PlanSettings, PlanTask
from planner.smooth_ocp import OcpSolution, quintic_chain
from planner.verify import verify as _verify
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams
from vehicle.yard import BOUNDARY, Slot

if TYPE_CHECKING:
    from planner.plan import Planner

__all__ = ["ALLEY_INTERVALS", "END_POS_TOL_M", "PRUNE_M", "AlleyEnd", "alley_end_errors",
           "plan_alley"]

ALLEY_INTERVALS = 32
"""Arc-length intervals per leg of the planner's OCP."""
PRUNE_M = 6.0
"""Pieces farther than this beyond the clearance from the seed's bodies are not constrained
(they are still certified, and added when the certificate finds them short)."""
MARGIN_M = 0.05
"""First margin over the clearance that the OCP keeps (m)."""
END_POS_TOL_M = 0.01
"""Allowed distance of the trailer axle from the stop position (m)."""
END_HEADING_TOL_RAD = math.radians(0.1)
"""Allowed trailer heading error at the end (rad)."""
_ROUNDS = 4
_INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed")
_Z_MARGIN = 2e-4
_U_MARGIN = 1e-3
_OUT_M = 2.0
_SEEDS = ((54.0, 10.0), (40.0, 5.0), (70.0, 15.0))
"""Seed shapes (turn out of the slot in degrees, line after it in m), tried in order."""


@dataclass(frozen=True)
class AlleyEnd:
    """Where the manoeuvre ends relative to the slot (trailer axle and headings)."""

    lateral_m: float
    """Trailer axle's signed offset from the slot's centre line (m, positive: left)."""
    along_m: float
    """Trailer axle's offset from the stop position along the slot (m, positive: out)."""
    trailer_heading_error_rad: float
    hitch_rad: float


def _stop_axle(slot: Slot, v: VehicleParams, stop_margin_m: float) -> np.ndarray:
    return slot.to_world(-(slot.depth_m - stop_margin_m) + v.trailer.rear_overhang_m, 0.0)


def alley_end_errors(state: np.ndarray, slot: Slot, v: VehicleParams,
                     stop_margin_m: float) -> AlleyEnd:
    """End errors of a final state (x, y, θ0, θ1, ·) against the slot's stop position."""
    th0, th1 = float(state[2]), float(state[3])
    axle = (np.asarray(state[:2], dtype=float)
            + v.coupling_offset_m * np.array([math.cos(th0), math.sin(th0)])
            - v.trailer_wheelbase_m * np.array([math.cos(th1), math.sin(th1)]))
    d = axle - _stop_axle(slot, v, stop_margin_m)
    return AlleyEnd(float(d @ slot.normal), float(d @ slot.direction),
                    math.remainder(th1 - slot.heading_rad, 2 * math.pi),
                    math.remainder(th0 - th1, 2 * math.pi))


# ----------------------------------------------------------------------------- seed


def _hitch_along(psi0: float, z: np.ndarray, ds: float, r: float, v: VehicleParams,
                 direction: float) -> np.ndarray:
    """ψ along a seed path (Euler on the shared model's ODE; enough for a seed)."""
    lengths = v.lengths
    psi = np.empty(z.size)
    psi[0] = psi0
    for k in range(z.size - 1):
        kap = z[k] / r  # curvature along the travel; the steering curvature is direction·kap
        slope = float(trailer_heading_slope(psi[k], 0.0, direction * kap, direction, lengths))
        psi[k + 1] = psi[k] + ds * (kap - slope)
    return psi


def _seed(task: PlanTask, v: VehicleParams, slot: Slot, offset: np.ndarray, n: int,
          stop: np.ndarray, turn_deg: float, line_m: float
          ) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Seed nodes (x, y, φ, z, ψ) per leg (local frame), inputs and lengths.

    The reverse leg is seeded by the way out of the slot driven forward (straight out, an
    arc at R_min towards the side the truck came from, a line), reversed; the forward leg by
    the Dubins path from the start to where that ends.
    """
    r = task.min_radius_m
    t = np.array([math.cos(task.start_heading_rad), math.sin(task.start_heading_rad)])
    turn = 1.0 if float(t @ slot.normal) > 0 else -1.0
    end_xy = stop + (v.trailer_wheelbase_m - v.coupling_offset_m) * slot.direction - offset
    pieces = ((_OUT_M, 0.0), (r * math.radians(turn_deg), turn / r), (line_m, 0.0))
    l_r = sum(p[0] for p in pieces)
    s = np.linspace(0.0, l_r, n + 1)
    edges = np.cumsum([0.0] + [p[0] for p in pieces])
    kap = np.array([pieces[min(int(np.searchsorted(edges, si, side="right")) - 1, 2)][1]
                    for si in s[:-1]] + [0.0])
    th = slot.heading_rad + np.concatenate([[0.0], np.cumsum(kap[:-1] * (l_r / n))])
    mid = 0.5 * (th[1:] + th[:-1])
    x = end_xy[0] + np.concatenate([[0.0], np.cumsum(l_r / n * np.cos(mid))])
    y = end_xy[1] + np.concatenate([[0.0], np.cumsum(l_r / n * np.sin(mid))])
    out_psi = _hitch_along(0.0, kap * r, l_r / n, r, v, 1.0)
    # reversed: travel heading θ0 + π, travel curvature −κ (s runs the other way)
    rev = np.column_stack([x, y, th + math.pi, -0.95 * kap * r, out_psi])[::-1].copy()
    cusp = (float(x[-1]), float(y[-1]), float(th[-1]))
    path = dubins_shortest((0.0, 0.0), task.start_heading_rad, cusp[:2], cusp[2], r)
    l_f = path.total_length
    sf = np.linspace(0.0, l_f, n + 1)
    poses = np.array([path.pose_at(si) for si in sf])
    edges_f = np.cumsum([0.0, *path.lengths])
    zf = np.array([path.curvatures[min(int(np.searchsorted(edges_f, si, side="right")) - 1, 2)]
                   for si in sf]) * r * 0.95
    zf[0] = task.start_curvature * r
    zf[-1] = 0.0
    phi = np.unwrap(poses[:, 2])
    psi_f = _hitch_along(task.start_hitch_rad, zf, l_f / n, r, v, 1.0)
    fwd = np.column_stack([poses[:, :2], phi, zf, psi_f])
    rev[:, 2] = phi[-1] + math.pi + (rev[:, 2] - rev[0, 2])  # the same branch as the cusp
    return [fwd, rev], [np.zeros(n), np.zeros(n)], np.array([max(l_f, 1.0), l_r])


def _pieces(task: PlanTask, offset: np.ndarray) -> tuple[list[Piece], np.ndarray]:
    """Obstacles and non-supporting boundary edges (segments), and the supporting edges as
    half-planes ``(H, 3)`` (outward normal, offset): local frame."""
    assert task.yard is not None
    out = [Piece(o.name, np.asarray(o.polygon, dtype=float) - offset)
           for o in task.yard.obstacles]
    planes = []
    if task.yard.boundary is not None:
        b = np.asarray(task.yard.boundary, dtype=float) - offset
        for i in range(b.shape[0]):
            e = b[(i + 1) % b.shape[0]] - b[i]
            nrm = np.array([e[1], -e[0]]) / float(np.hypot(*e))  # outward (CCW polygon)
            if np.all((b - b[i]) @ nrm <= 1e-9 * (1.0 + float(np.abs(b).max()))):
                planes.append([nrm[0], nrm[1], float(nrm @ b[i])])
            else:
                out.append(Piece(BOUNDARY, np.array([b[i], b[(i + 1) % b.shape[0]]])))
    return out, np.array(planes).reshape(-1, 3)


def _init_lines(corners: np.ndarray, polys: np.ndarray) -> np.ndarray:
    """Lines (N, 2, K, 2) from the piece's centroid towards the body's, midway between."""
    body_c = corners.mean(axis=2)
    d = body_c[:, :, None, :] - polys.mean(axis=1)[None, None, :, :]
    phi = np.arctan2(d[..., 1], d[..., 0])
    nrm = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    lo = np.einsum("nbkd,nbid->nbki", nrm, corners).min(axis=-1)
    hi = np.einsum("nbkd,kvd->nbkv", nrm, polys).max(axis=-1)
    return np.stack([phi, 0.5 * (lo + hi)], axis=-1)


# ----------------------------------------------------------------------------- certificate


@dataclass(frozen=True)
class _Outcome:
    curves: tuple[PiecewiseBezier, PiecewiseBezier]
    traces: list[LegTrace]
    cert: ManoeuvreCertificate
    failed: list[str]
    radius: float
    sharpness: tuple[float, float]
    end: AlleyEnd
    violations: dict[str, float]


def _leg_curve(sol: AlleySolution, i: int, r: float, sigma: float,
               offset: np.ndarray) -> tuple[PiecewiseBezier, PlanTask]:
    nodes = sol.nodes[i]
    four = np.column_stack([nodes[:, :3], nodes[:, 3] / r])
    ocp = OcpSolution(x=sol.w, nodes=four, sharpness=sol.inputs[i] * sigma,
                      length_m=sol.lengths[i], objective=0.0, return_status=sol.return_status,
                      solver_success=sol.solver_success, iterations=sol.iterations,
                      solve_time_s=sol.solve_time_s)
    local = PlanTask(start_xy=tuple(nodes[0, :2]), start_heading_rad=float(nodes[0, 2]),
                     goal_xy=tuple(nodes[-1, :2]), goal_heading_rad=float(nodes[-1, 2]),
                     start_curvature=float(four[0, 3]), min_radius_m=r)
    curve = quintic_chain(ocp, local, sigma, end_curvature=float(four[-1, 3]))
    world = replace(local, start_xy=tuple(nodes[0, :2] + offset),
                    goal_xy=tuple(nodes[-1, :2] + offset))
    return curve.translated(offset), world


def _certify(sol: AlleySolution, task: PlanTask, settings: PlanSettings,
             sigmas: tuple[float, float], offset: np.ndarray) -> _Outcome:
    assert task.vehicle is not None and task.slot is not None
    v, r = task.vehicle, task.min_radius_m
    curves, violations, failed = [], {}, []
    radius, rates = math.inf, []
    for i, name in enumerate(("forward", "reverse")):
        curve, leg_task = _leg_curve(sol, i, r, sigmas[i], offset)
        chk = _verify(curve, leg_task, "g2", sigmas[i], 0.0)
        for key, val in chk.violations.items():
            violations[f"{name}.{key}"] = val
        failed += [f"{name}.{k}" for k in chk.failed if k not in ("end_curvature",)]
        k_end = float(metrics.curvature(curve, float(curve.n_segments)))
        violations[f"{name}.end_curvature"] = abs(k_end - sol.nodes[i][-1, 3] / r)
        if violations[f"{name}.end_curvature"] > 1e-6 / r:
            failed.append(f"{name}.end_curvature")
        radius = min(radius, chk.radius)
        rates.append(chk.rate)
        curves.append(curve)
    k_cusp_f = float(metrics.curvature(curves[0], float(curves[0].n_segments)))
    k_cusp_r = float(metrics.curvature(curves[1], 0.0))
    violations["cusp_steering"] = abs(k_cusp_f + k_cusp_r)  # steering κ0 = d·k
    if settings.cusp_steering == "continuous" and violations["cusp_steering"] > 1e-6 / r:
        failed.append("cusp_steering")
    kb = 1.0 / max(radius, 1e-9)
    th0 = task.start_heading_rad
    fwd = trace_leg(curves[0], "forward", th0 - task.start_hitch_rad, v, kb)
    rev = trace_leg(curves[1], "reverse", float(fwd.states[-1, 3]), v, kb)
    lam = (1.0 + abs(v.coupling_offset_m) * kb) / v.trailer_wheelbase_m
    carried = fwd.heading_error_rad * math.exp(lam * rev.leg.length_m)
    rev = replace(rev, heading_error_rad=rev.heading_error_rad + carried)
    traces = [fwd, rev]
    cert = certify_legs(traces, task)
    failed += cert.failed(task)
    end = alley_end_errors(rev.states[-1], task.slot, v, task.stop_margin_m)
    violations["end_position"] = math.hypot(end.lateral_m, end.along_m)
    violations["end_trailer_heading"] = abs(end.trailer_heading_error_rad)
    violations["end_hitch"] = max(0.0, abs(end.hitch_rad) + rev.heading_error_rad
                                  - math.radians(settings.end_hitch_deg))
    if violations["end_position"] > END_POS_TOL_M:
        failed.append("end_position")
    if violations["end_trailer_heading"] > END_HEADING_TOL_RAD + rev.heading_error_rad:
        failed.append("end_trailer_heading")
    if violations["end_hitch"] > 0.0:
        failed.append("end_hitch")
    return _Outcome((curves[0], curves[1]), traces, cert, failed, radius,
                    (rates[0], rates[1]), end, violations)


# ----------------------------------------------------------------------------- plan


def _result(task: PlanTask, settings: PlanSettings, out: _Outcome | None, sol: AlleySolution | None,
            success: bool, status: PlanStatus, reason: str, iterations: int,
            t0: float) -> PlanResult:
    nan = math.nan
    if out is None:
        return PlanResult(success=False, status=status,
                          return_status=sol.return_status if sol else "not_solved",
                          reason=reason, model=settings.model, continuity=settings.continuity,
                          iterations=iterations, solve_time_s=time.perf_counter() - t0,
                          curve=None, length_m=nan, min_radius_m=nan, start_heading_deg=nan,
                          end_heading_deg=nan, lower_bound_length_m=nan, length_ratio=nan,
                          max_sharpness_per_m2=nan)
    legs = tuple(tr.leg for tr in out.traces)
    assert sol is not None
    return PlanResult(
        success=success, status=status, return_status=sol.return_status, reason=reason,
        model=settings.model, continuity=settings.continuity, iterations=iterations,
        solve_time_s=time.perf_counter() - t0, curve=out.curves[0],
        length_m=float(sum(leg.length_m for leg in legs)), min_radius_m=out.radius,
        start_heading_deg=math.degrees(task.start_heading_rad),
        end_heading_deg=math.degrees(float(out.traces[1].states[-1, 2])),
        lower_bound_length_m=nan, length_ratio=nan,
        max_sharpness_per_m2=max(out.sharpness), violations=dict(out.violations),
        dubins_word="alley-dock", legs=legs, clearance_m=out.cert.clearance_m,
        clearance_by_obstacle_m=dict(out.cert.by_obstacle_m),
        max_hitch_deg=math.degrees(out.cert.max_hitch_rad))


def _reason(out: _Outcome, task: PlanTask, settings: PlanSettings) -> str:
    legs = [tr.leg.length_m for tr in out.traces]
    text = (f"Alley dock with one cusp: forward {legs[0]:.2f} m, reverse {legs[1]:.2f} m "
            f"(total {sum(legs):.2f} m); tractor rear-axle paths are certified G2 quintic "
            f"chains, R >= {out.radius:.2f} m (R_min {task.min_radius_m:g} m), |dκ/ds| <= "
            f"{out.sharpness[0]:.4f} / {out.sharpness[1]:.4f} 1/m² forward / reverse; "
            f"certified |hitch| <= {math.degrees(out.cert.max_hitch_rad):.2f}°")
    if task.has_yard:
        assert task.yard is not None
        text += (f", certified clearance >= {out.cert.clearance_m:.3f} m "
                 f"(required {task.yard.clearance_m:g} m)")
    return text + f"; cusp steering {settings.cusp_steering}."


def _failure(out: _Outcome, task: PlanTask) -> str:
    parts = []
    if task.yard is not None and "clearance" in out.failed:
        names = ", ".join(out.cert.blocking(task)) or "?"
        parts.append(f"blocked by {names}: the best certified clearance reached is "
                     f"{out.cert.clearance_m:.3f} m < the required {task.yard.clearance_m:g} m")
    rest = [k for k in out.failed if k != "clearance"]
    if rest:
        parts.append("certificates failed: " + ", ".join(rest))
    return "No certified alley dock with one cusp: " + "; ".join(parts) + "."


def plan_alley(task: PlanTask, settings: PlanSettings, planner: Planner) -> PlanResult:
    """Plan and certify the one-cusp alley dock for ``task`` (module docstring); never raises."""
    t0 = time.perf_counter()
    if task.vehicle is None or task.slot is None:
        return _result(task, settings, None, None, False, "invalid_task",
                       "The alley dock needs the vehicle and the slot (the slot defines the "
                       "end).", 0, t0)
    v, slot, r = task.vehicle, task.slot, task.min_radius_m
    if abs(task.start_curvature) * r > 1.0:
        return _result(task, settings, None, None, False, "invalid_task",
                       f"The start curvature {task.start_curvature:g} 1/m is beyond "
                       f"1/R_min = {1 / r:g} 1/m.", 0, t0)
    n = ALLEY_INTERVALS
    offset = np.asarray(task.start_xy, dtype=float)
    stop = _stop_axle(slot, v, task.stop_margin_m)
    sig_f = task.sharpness_per_m2
    sigmas = (sig_f, sig_f * v.forward_speed_mps / v.reverse_speed_mps)
    best: tuple[_Outcome, AlleySolution] | None = None
    iterations = 0
    sol: AlleySolution | None = None
    pieces, all_planes = _pieces(task, offset) if task.has_yard else ([], np.zeros((0, 3)))
    clearance = task.yard.clearance_m if task.yard is not None else 0.0
    start = np.array([0.0, 0.0, task.start_heading_rad, task.start_curvature * r,
                      task.start_hitch_rad])
    end_hitch = 0.8 * math.radians(settings.end_hitch_deg)
    for turn_deg, line_m in _SEEDS:  # the next shape only when IPOPT fails from this one
        margin, z_max, u_max = MARGIN_M, 1.0 - _Z_MARGIN, 1.0 - _U_MARGIN
        w: np.ndarray | None = None
        ocp: AlleyOcp | None = None
        nodes, inputs, lengths = _seed(task, v, slot, offset, n, stop, turn_deg, line_m)
        corners = np.concatenate([body_corners(node_states(nodes[i], d), v)
                                  for i, d in enumerate((1.0, -1.0))])
        chosen = near(pieces, corners, clearance + PRUNE_M) if pieces else []
        reach = (corners.reshape(-1, 2) @ all_planes[:, :2].T - all_planes[:, 2]).max(axis=0)
        planes = all_planes[reach >= -(clearance + PRUNE_M)]
        far = corners.reshape(-1, 2).max(axis=0) + 200.0
        seed_th1 = float(nodes[1][-1, 2]) + math.pi  # the seed's branch of the slot heading
        th_end = seed_th1 + math.remainder(slot.heading_rad - seed_th1, 2 * math.pi)
        for _ in range(_ROUNDS):
            k_obs = bucket(max(len(chosen), 1), (2, 4, 6, 8, 12, 16, 24, 32))
            n_v = bucket(max([pieces[i].vertices.shape[0] for i in chosen] + [3]), (4, 8, 16))
            n_h = bucket(max(planes.shape[0], 1), (2, 4, 8, 16, 32, 64))
            new = planner.build(AlleyOcp, n, k_obs, n_v, settings.cusp_steering == "continuous",
                                settings.max_iter, settings.solver_options, n_h)
            polys = padded(pieces, chosen, k_obs, n_v, far)
            padded_planes = np.vstack([planes, np.tile([0.0, 0.0, 1e3],
                                                       (n_h - planes.shape[0], 1))])
            if w is None or new is not ocp:
                if w is not None and ocp is not None:
                    nd, ip, lg, _ = ocp.unpack(w)
                    nodes, inputs, lengths = nd, ip, lg
                lines = [_init_lines(body_corners(node_states(nodes[i], d), v)[1:], polys)
                         for i, d in enumerate((1.0, -1.0))]
                w = new.pack(nodes, inputs, lengths, lines)
            ocp = new
            p = ocp.parameters(v, r, sigmas, clearance + margin, stop - offset, th_end, polys,
                               padded_planes, settings.weights.length, settings.weights.smoothness)
            sol = ocp.solve(w, p, start, v.max_hitch_rad, end_hitch, z_max, u_max)
            iterations += sol.iterations
            if not sol.solver_success:
                break  # next seed
            w = sol.w
            out = _certify(sol, task, settings, sigmas, offset)
            if best is None or len(out.failed) <= len(best[0].failed):
                best = (out, sol)
            if not out.failed:
                return _result(task, settings, out, sol, True, "solved"
                               if sol.return_status == "Solve_Succeeded" else "acceptable",
                               _reason(out, task, settings), iterations, t0)
            if "clearance" in out.failed and task.yard is not None:
                names = set(out.cert.blocking(task))
                added = [i for i, pc in enumerate(pieces) if pc.name in names and i not in chosen]
                more_planes = BOUNDARY in names and planes.shape[0] < all_planes.shape[0]
                chosen = chosen + added
                if more_planes:
                    planes = all_planes
                if not added and not more_planes:  # constrained and still short: between nodes
                    margin += (task.yard.clearance_m - out.cert.clearance_m) + 0.01
            if any(k.endswith(("curvature", "sharpness")) for k in out.failed):
                z_max *= 1.0 - 10 * _Z_MARGIN
                u_max *= 1.0 - 10 * _U_MARGIN
            if "hitch" in out.failed:
                break
        if best is not None:
            break  # solved and certified short: tightening, not the seed, is the issue
    if best is not None:
        return _result(task, settings, best[0], best[1], False, "infeasible",
                       _failure(best[0], task), iterations, t0)
    assert sol is not None
    kept = ", ".join(sorted({pieces[i].name for i in chosen})) or "nothing"
    if sol.return_status in _INFEASIBLE:
        return _result(task, settings, None, sol, False, "infeasible",
                       f"No alley dock with one cusp: from none of {len(_SEEDS)} seeds does "
                       f"IPOPT find a manoeuvre that keeps {clearance:g} m from {kept} "
                       f"({sol.return_status}); the apron is too "
                       f"shallow for one cusp (pull-ups are not implemented).", iterations, t0)
    return _result(task, settings, None, sol, False, "solver_failed",
                   f"No alley dock with one cusp: from each of {len(_SEEDS)} seeds the OCP "
                   f"stopped without a solution (last: {sol.return_status}) "
                   f"(constraints kept from {kept}); nothing is certified.", iterations, t0)
