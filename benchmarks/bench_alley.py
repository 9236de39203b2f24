"""The alley dock: a fine-grid reference OCP beside the planner, lengths and times as ratios.

The reference is independent of :mod:`planner.manoeuvres.alley`'s formulation so it can check
it: direct multiple shooting in arc length on the shared model
(:func:`vehicle.kinematics.dynamics` with unit speed of direction d = ±1 and the input dδ/ds,
i.e. the time model divided by |v|),
state (x, y, θ0, θ1, δ), two legs (forward, cusp, reverse) with free lengths, and its own
collision formulation: at every node the exact distance from a point to a rectangle,
``|max(|u| − hu, 0), max(|w| − hw, 0)|`` (C1 outside the rectangle, where the constraint
lives), for the obstacles' corners against both body rectangles *and* for the bodies' corners
plus points along the trailer's long sides against the obstacle rectangles. The drivable area
is half-planes (apron wall, apron sides, slot back) plus two rectangles that stand for the dock
face beside the stall row. Bounds: |κ| <= 1/R_min, |dκ/ds| <= δ̇_max / (L0 v) with each leg's
speed, |ψ| <= ψ_max, the start at rest with its steering, the end with the trailer axle at
the stop position, the trailer along the slot and |ψ| <= end_hitch_deg. The steering may jump
at the cusp (at rest). The result is re-integrated densely from its inputs and checked with
:func:`vehicle.clearance.certify_path_clearance`. The reference keeps the clearance at its
nodes only, so between them the dense check may find a few millimetres less (printed, and
``ok`` is then False): it is a slight relaxation of the certified problem, its length a
little *below* the certified optimum, and the printed ratio planner / reference an upper bound
on the planner's gap.

The planner (:func:`planner.plan` with ``manoeuvre="alley-dock"``) runs ``--repeats`` times
on the same task, each from scratch: only its built solver is reused, built by a first plan
of the mirrored task. Its median wall and CPU times are printed beside the reference's.

``--legs 2 3 4`` instead measures one OCP iteration by number of legs: each OCP of the
planner's grid solved once from its seed on dock-alley, iterations, CPU and wall time per
iteration, the share of the function evaluations (the rest is IPOPT and MUMPS), the sizes and
nonzeros, each as a ratio to the first; "before" with every leg constraining the union of the
pieces, "after" each leg its own. ``--failing`` instead plans failing tasks (and dock-alley)
with the planner's measures off ("before": no necessary conditions, the coarse solve's old
iteration limit, the union of pieces) and on ("after"), side by side in one run.

    python benchmarks/bench_alley.py [--nodes N] [--repeats K] [--json PATH] [--apron-bisect]
        [--apron-range LO HI] [--skip-planner] [--legs L ...] [--failing]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from vehicle.clearance import certify_hitch, certify_path_clearance
from vehicle.kinematics import dynamics
from vehicle.params import VehicleParams
from vehicle.yard import Slot, Yard, dock_yard

R_MIN = 15.0
CLEARANCE = 0.3
STOP_MARGIN = 0.5
END_HITCH_DEG = 1.0
SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
START = (-30.0, 18.0, 0.0)  # rear axle 30 m left of the centre line, 18 m out, heading +x


def dock_alley_yard(apron_depth_m: float = 36.0, stall_width_m: float = 3.6) -> Yard:
    """The dock-alley yard: three occupied stalls each side, apron 60 m to each side."""
    return dock_yard(SLOT, clearance_m=CLEARANCE, apron_depth_m=apron_depth_m,
                     apron_half_width_m=60.0, stall_width_m=stall_width_m, left=3, right=3,
                     occupied=(-3, -2, -1, 1, 2, 3))


@dataclass(frozen=True)
class _Box:
    """A rectangle: centre, unit axis along its length, half length, half width."""

    c: np.ndarray
    t: np.ndarray
    hu: float
    hw: float

    @staticmethod
    def of(poly: np.ndarray) -> _Box:
        p = np.asarray(poly, dtype=float)
        e0, e1 = p[1] - p[0], p[2] - p[1]
        if abs(float(np.dot(e0, e1))) > 1e-6 * float(np.dot(e0, e0)) or p.shape[0] != 4:
            raise ValueError("the reference OCP handles rectangular obstacles only")
        if np.linalg.norm(e0) < np.linalg.norm(e1):
            e0, e1 = e1, e0
        return _Box(p.mean(axis=0), e0 / np.linalg.norm(e0), float(np.linalg.norm(e0)) / 2,
                    float(np.linalg.norm(e1)) / 2)

    def corners(self) -> np.ndarray:
        n = np.array([-self.t[1], self.t[0]])
        return np.array([self.c + su * self.hu * self.t + sw * self.hw * n
                         for su, sw in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def _dist(px: Any, py: Any, cx: Any, cy: Any, tx: Any, ty: Any, hu: Any, hw: Any) -> Any:
    """Distance of a point to a rectangle (outside; inside: minus the depth, for gradients)."""
    dx, dy = px - cx, py - cy
    du = ca.fabs(dx * tx + dy * ty) - hu
    dw = ca.fabs(-dx * ty + dy * tx) - hw
    out = ca.sqrt(ca.fmax(du, 0) ** 2 + ca.fmax(dw, 0) ** 2 + 1e-8)
    return out + ca.fmin(ca.fmax(du, dw), 0)


def _body_points(st: Any, v: VehicleParams, side_points: int = 3) -> tuple[list, list]:
    """Body frames (centre, axis, half sizes) and sample points of both bodies at a state."""
    x, y, th0, th1 = st[0], st[1], st[2], st[3]
    a, l1 = v.coupling_offset_m, v.trailer_wheelbase_m
    ax = x + a * ca.cos(th0) - l1 * ca.cos(th1)
    ay = y + a * ca.sin(th0) - l1 * ca.sin(th1)
    frames, points = [], []
    for (ox, oy, th, body, extra) in ((x, y, th0, v.tractor, 0), (ax, ay, th1, v.trailer,
                                                                  side_points)):
        c, s = ca.cos(th), ca.sin(th)
        mid = (body.front_m - body.rear_overhang_m) / 2
        frames.append((ox + mid * c, oy + mid * s, c, s, body.length_m / 2, body.width_m / 2))
        half = body.width_m / 2
        lons = [-body.rear_overhang_m, body.front_m]
        lons += list(np.linspace(-body.rear_overhang_m, body.front_m, extra + 2)[1:-1])
        for lon in lons:
            for lat in (-half, half):
                points.append((ox + lon * c - lat * s, oy + lon * s + lat * c))
    return frames, points


class ReferenceOcp:
    """The two-leg alley-dock OCP on ``nodes`` intervals per leg (module docstring)."""

    def __init__(self, yard: Yard, vehicle: VehicleParams, slot: Slot, nodes: int = 120,
                 apron_depth_m: float = 36.0) -> None:
        self.v, self.slot, self.n = vehicle, slot, int(nodes)
        n = self.n
        lengths = vehicle.lengths
        sig = [vehicle.max_steer_rate_radps / (vehicle.tractor_wheelbase_m * sp)
               for sp in (vehicle.forward_speed_mps, vehicle.reverse_speed_mps)]
        xs = [ca.SX.sym(f"X{leg}", 5, n + 1) for leg in range(2)]
        us = [ca.SX.sym(f"U{leg}", n) for leg in range(2)]
        ls = ca.SX.sym("L", 2)
        g, lbg, ubg = [], [], []

        def add(expr: Any, lo: float, hi: float) -> None:
            g.append(expr)
            lbg.extend([lo] * int(expr.numel()))
            ubg.extend([hi] * int(expr.numel()))

        obstacles = [_Box.of(o.polygon) for o in yard.obstacles]
        # the dock face beside the stall row, as two big blocks (slot frame → world)
        row = 3.5 * slot.width_m
        for sgn in (-1.0, 1.0):
            centre = slot.to_world(-50.0, sgn * (row + 50.0))
            obstacles.append(_Box(centre, slot.direction, 50.0, 50.0))
        req = yard.clearance_m + 1e-3
        for leg in range(2):
            d = 1.0 if leg == 0 else -1.0
            h = ls[leg] / n
            for k in range(n):
                xk, uk = xs[leg][:, k], ca.vertcat(d, us[leg][k])
                k1 = dynamics(xk, uk, lengths)
                k2 = dynamics(xk + h / 2 * k1, uk, lengths)
                k3 = dynamics(xk + h / 2 * k2, uk, lengths)
                k4 = dynamics(xk + h * k3, uk, lengths)
                add(xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4) - xs[leg][:, k + 1], 0.0, 0.0)
                dl = xs[leg][4, k]
                add(us[leg][k] / (vehicle.tractor_wheelbase_m * ca.cos(dl) ** 2) / sig[leg],
                    -1.0, 1.0)
            for k in range(1, n + 1):
                st = xs[leg][:, k]
                add(st[2] - st[3], -vehicle.hitch_limit_rad, vehicle.hitch_limit_rad)
                frames, points = _body_points(st, vehicle)
                along = [(px - slot.x_m) * slot.direction[0] + (py - slot.y_m) * slot.direction[1]
                         for px, py in points]
                side = [(px - slot.x_m) * slot.normal[0] + (py - slot.y_m) * slot.normal[1]
                        for px, py in points]
                add(ca.vertcat(*along), -slot.depth_m + req, apron_depth_m - req)
                add(ca.vertcat(*side), -60.0 + req, 60.0 - req)
                cons = []
                for ob in obstacles:
                    for px, py in points:
                        cons.append(_dist(px, py, ob.c[0], ob.c[1], ob.t[0], ob.t[1], ob.hu,
                                          ob.hw))
                    for qx, qy in ob.corners():
                        for fx, fy, c, s, hu, hw in frames:
                            cons.append(_dist(qx, qy, fx, fy, c, s, hu, hw))
                add(ca.vertcat(*cons), req, math.inf)
        # cusp: pose continuous; steering may jump (at rest)
        add(xs[0][:4, n] - xs[1][:4, 0], 0.0, 0.0)
        end = xs[1][:, n]
        axle = ca.vertcat(end[0] + vehicle.coupling_offset_m * ca.cos(end[2])
                          - vehicle.trailer_wheelbase_m * ca.cos(end[3]),
                          end[1] + vehicle.coupling_offset_m * ca.sin(end[2])
                          - vehicle.trailer_wheelbase_m * ca.sin(end[3]))
        add(axle - ca.DM(self.stop_axle()), 0.0, 0.0)
        w = ca.vertcat(ca.vec(xs[0]), ca.vec(xs[1]), us[0], us[1], ls)
        reg = 1e-3 * (ca.sumsqr(us[0]) * ls[0] + ca.sumsqr(us[1]) * ls[1]) / n
        self.nw = int(w.numel())
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": 3000, "ipopt.tol": 1e-8}
        self.solver = ca.nlpsol("alley_ref", "ipopt",
                                {"x": w, "f": ls[0] + ls[1] + reg, "g": ca.vertcat(*g)}, opts)
        self.sig = sig

    def stop_axle(self) -> np.ndarray:
        """The trailer axle at the stop: rear edge ``STOP_MARGIN`` before the slot's back."""
        along = -(self.slot.depth_m - STOP_MARGIN) + self.v.trailer.rear_overhang_m
        return self.slot.to_world(along, 0.0)

    def bounds(self, start: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        n, v = self.n, self.v
        dmax = math.atan(v.tractor_wheelbase_m / R_MIN)
        inf = math.inf
        lo = [np.tile([-inf, -inf, -inf, -inf, -dmax], (n + 1, 1)) for _ in range(2)]
        hi = [np.tile([inf, inf, inf, inf, dmax], (n + 1, 1)) for _ in range(2)]
        lo[0][0] = hi[0][0] = [start[0], start[1], start[2], start[2], 0.0]
        th = self.slot.heading_rad
        lo[1][n, 3] = hi[1][n, 3] = th
        eh = math.radians(END_HITCH_DEG)
        lo[1][n, 2], hi[1][n, 2] = th - eh, th + eh
        lbx = np.concatenate([lo[0].T.ravel(order="F"), lo[1].T.ravel(order="F"),
                              np.full(2 * n, -inf), [1.0, 1.0]])
        ubx = np.concatenate([hi[0].T.ravel(order="F"), hi[1].T.ravel(order="F"),
                              np.full(2 * n, inf), [200.0, 200.0]])
        return lbx, ubx

    def guess(self, start: tuple[float, float, float]) -> np.ndarray:
        """A hand-made guess: straight on past the slot, a left arc, then straight back in."""
        n, v = self.n, self.v
        lengths = v.lengths
        turn = math.radians(60.0)
        l_fwd = 40.0 + R_MIN * turn
        f = [np.array([start[0], start[1], start[2], start[2], 0.0])]
        h = l_fwd / n
        for k in range(n):
            st = f[-1]
            s = (k + 0.5) * h
            delta = math.atan(v.tractor_wheelbase_m / R_MIN) if s > 40.0 else 0.0
            st = np.array([st[0], st[1], st[2], st[3], delta])
            f.append(st + h * dynamics(st, [1.0, 0.0], lengths))
        fwd = np.array(f)
        cusp = fwd[-1]
        th = self.slot.heading_rad
        reach = v.trailer_wheelbase_m - v.coupling_offset_m
        end_xy = self.stop_axle() + reach * self.slot.direction
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        rev = np.column_stack([(1 - t) * cusp[:2] + t * end_xy,
                               (1 - t[:, 0]) * cusp[2] + t[:, 0] * th,
                               (1 - t[:, 0]) * cusp[3] + t[:, 0] * th, np.zeros(n + 1)])
        l_rev = float(np.linalg.norm(cusp[:2] - end_xy)) * 1.2
        return np.concatenate([fwd.ravel(), rev.ravel(), np.zeros(2 * n), [l_fwd, l_rev]])

    def solve(self, w0: np.ndarray, start: tuple[float, float, float]) -> dict[str, Any]:
        lbx, ubx = self.bounds(start)
        t = time.perf_counter()
        sol = self.solver(x0=np.clip(w0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=self.lbg,
                          ubg=self.ubg)
        elapsed = time.perf_counter() - t
        w = np.asarray(sol["x"]).ravel()
        n = self.n
        m = 5 * (n + 1)
        return {"w": w, "status": self.solver.stats()["return_status"],
                "iterations": int(self.solver.stats()["iter_count"]), "time_s": elapsed,
                "forward": w[:m].reshape(n + 1, 5), "reverse": w[m:2 * m].reshape(n + 1, 5),
                "lengths": (float(w[-2]), float(w[-1]))}


def dense_check(res: dict[str, Any], v: VehicleParams, yard: Yard,
                sub: int = 20) -> dict[str, float]:
    """Re-integrate each leg densely from its nodes' inputs and certify clearance and hitch."""
    n = res["forward"].shape[0] - 1
    w = res["w"]
    us = (w[10 * (n + 1):10 * (n + 1) + n], w[10 * (n + 1) + n:10 * (n + 1) + 2 * n])
    least, hitch, defect = math.inf, 0.0, 0.0
    k_max = 1.0 / R_MIN
    state = None
    for leg, key in enumerate(("forward", "reverse")):
        nodes = res[key]
        d = 1.0 if leg == 0 else -1.0
        h = res["lengths"][leg] / (n * sub)
        st = nodes[0].copy() if state is None else np.r_[state[:4], nodes[0, 4]]
        traj = [st]
        for k in range(n):
            for _ in range(sub):
                u = [d, us[leg][k]]
                k1 = dynamics(st, u, v.lengths)
                k2 = dynamics(st + h / 2 * k1, u, v.lengths)
                k3 = dynamics(st + h / 2 * k2, u, v.lengths)
                k4 = dynamics(st + h * k3, u, v.lengths)
                st = st + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                traj.append(st)
            defect = max(defect, float(np.max(np.abs(st[:4] - nodes[k + 1, :4]))))
        arr = np.array(traj)
        s = np.linspace(0.0, res["lengths"][leg], arr.shape[0])
        rep = certify_path_clearance(s, arr, k_max, v, yard)
        least = min(least, rep.min_m)
        hitch = max(hitch, certify_hitch(s, arr, k_max, v.lengths))
        state = arr[-1]
    return {"clearance_m": least, "max_hitch_deg": math.degrees(hitch), "defect_m": defect}


def reference(apron_depth_m: float = 36.0, nodes: int = 120,
              start: tuple[float, float, float] = START) -> dict[str, Any]:
    """Solve the reference OCP for the dock-alley task (at an apron depth) and check it."""
    v = VehicleParams()
    yard = dock_alley_yard(apron_depth_m)
    ocp = ReferenceOcp(yard, v, SLOT, nodes, apron_depth_m)
    res = ocp.solve(ocp.guess(start), start)
    chk = dense_check(res, v, yard)
    ok = (res["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
          and chk["clearance_m"] >= CLEARANCE - 1e-3 and chk["max_hitch_deg"] <= v.hitch_limit_deg)
    return {**res, **chk, "ok": ok, "length_m": sum(res["lengths"])}


def _planner_task(start: tuple[float, float, float] = START, apron_depth_m: float = 36.0
                  ) -> Any:
    from planner.settings import PlanTask

    return PlanTask(start_xy=start[:2], start_heading_rad=start[2], goal_xy=(0.0, 30.0),
                    goal_heading_rad=math.pi / 2, min_radius_m=R_MIN, vehicle=VehicleParams(),
                    slot=SLOT, yard=dock_alley_yard(apron_depth_m), stop_margin_m=STOP_MARGIN)


def planner_runs(repeats: int) -> dict[str, Any]:
    """plan() on dock-alley ``repeats`` times, each from scratch (only the built solver is
    reused: it is built first by planning the mirrored task)."""
    from planner.plan import plan
    from planner.settings import PlanSettings

    settings = PlanSettings(manoeuvre="alley-dock", end_hitch_deg=END_HITCH_DEG)
    mirrored = (-START[0], START[1], math.pi - START[2])
    t = time.perf_counter()
    warm = plan(_planner_task(mirrored), settings)
    build = time.perf_counter() - t
    walls, cpus, res = [], [], None
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        res = plan(_planner_task(), settings)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    assert res is not None
    return {"status": res.status, "success": res.success, "length_m": res.length_m,
            "legs": [{"direction": leg.direction, "length_m": leg.length_m} for leg in res.legs],
            "clearance_m": res.clearance_m, "max_hitch_deg": res.max_hitch_deg,
            "iterations": res.iterations, "median_wall_s": statistics.median(walls),
            "median_cpu_s": statistics.median(cpus), "walls_s": walls,
            "mirrored_first_plan_s": build, "mirrored_status": warm.status,
            "mirrored_length_m": warm.length_m}


def apron_bisection(lo: float, hi: float, nodes: int, tol: float = 0.25) -> dict[str, Any]:
    """Smallest apron depth at which the reference finds a checked one-cusp dock (bisection
    between an infeasible ``lo`` and a feasible ``hi``)."""
    probes = []
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        r = reference(mid, nodes)
        probes.append({"apron_depth_m": mid, "ok": r["ok"], "length_m": r["length_m"]})
        print(f"  apron {mid:.2f} m: {r['status']}, ok={r['ok']}, L = {r['length_m']:.2f} m")
        lo, hi = (lo, mid) if r["ok"] else (mid, hi)
    return {"min_apron_depth_m": hi, "probes": probes}


# ------------------------------------------------------------------ --legs: one OCP iteration


def leg_iterations(legs: list[int]) -> list[dict[str, Any]]:
    """Each number of legs' OCP (the planner's grid, the pieces its seed comes near) solved
    once from the first seed shape on dock-alley: iterations and CPU/wall per iteration."""
    from planner import Planner
    from planner.manoeuvres import alley, alley_stages
    from planner.manoeuvres.alley_seed import SEED_SHAPES, seed
    from planner.ocp.alley_ocp import leg_directions
    from planner.settings import PlanSettings

    task, settings = _planner_task(), PlanSettings(manoeuvre="alley-dock")
    # the planner's own stages: this measures exactly what plan() solves
    su = alley_stages.setup(task, settings, Planner(settings).problems)
    rows = []
    for n_legs in legs:
        dirs = leg_directions(n_legs)
        sd = seed(su.task, su.v, su.slot, su.offset, alley.ALLEY_INTERVALS, su.stop,
                  *SEED_SHAPES[0], dirs)
        at = alley_stages.attempt(su, sd, not alley.PER_LEG_PIECES)
        warm = alley_stages.warm_start(su, at, at.bounds, sd, None)
        ocp = warm.ocp
        c = time.process_time()
        sol = alley_stages.fine(su, at, at.bounds, warm)
        cpu = time.process_time() - c
        stats = ocp._solver.stats()
        fun = sum(float(v) for k, v in stats.items() if k.startswith("t_proc_nlp"))
        jac = ocp._solver.get_function("nlp_jac_g").sparsity_out(1).nnz()
        hess = ocp._solver.get_function("nlp_hess_l").sparsity_out(0).nnz()
        it = max(sol.iterations, 1)
        rows.append({"legs": n_legs, "intervals": ocp.n, "pieces": list(ocp.pieces),
                     "variables": ocp.n_w, "constraints": ocp.n_eq + ocp.n_col,
                     "nnz_jac_g": jac, "nnz_hess_l": hess, "status": sol.return_status,
                     "iterations": sol.iterations, "cpu_s": cpu, "wall_s": sol.solve_time_s,
                     "cpu_per_iter_ms": 1e3 * cpu / it,
                     "wall_per_iter_ms": 1e3 * sol.solve_time_s / it,
                     "function_share": fun / cpu if cpu > 0 else math.nan,
                     "lengths_m": list(sol.lengths)})
    return rows


def _print_legs(rows: list[dict[str, Any]]) -> None:
    base = rows[0]
    print("legs  vars   cons  nnz(J)  nnz(H)  it   CPU/it ms  wall/it ms  f-eval  "
          "size x  CPU/it x  status")
    for r in rows:
        print(f"{r['legs']:4d} {r['variables']:5d} {r['constraints']:6d} {r['nnz_jac_g']:7d} "
              f"{r['nnz_hess_l']:7d} {r['iterations']:4d} {r['cpu_per_iter_ms']:10.1f} "
              f"{r['wall_per_iter_ms']:11.1f} {r['function_share']:6.0%} "
              f"{r['variables'] / base['variables']:7.2f} "
              f"{r['cpu_per_iter_ms'] / base['cpu_per_iter_ms']:9.2f}  {r['status']}")


# ------------------------------------------------------- --failing: fast failure, before/after

_FAILING = {  # name: (start, apron depth, max_legs)
    "too-shallow-8m": ((-30.0, 5.0, 0.0), 8.0, 4),
    "too-shallow-6m": ((-30.0, 3.0, 0.0), 6.0, 4),
    "wall-one-cusp": ((-30.0, 26.0, math.pi / 2), 36.0, 2),
    "dock-alley": (START, 36.0, 4),
}
_BEFORE_COARSE_MAX_ITER = 150
"""The coarse solve's iteration limit before the fast-failure measures."""


@contextmanager
def _measures(on: bool) -> Iterator[None]:
    """The planner with its measures on, or off as they were before (no necessary
    conditions, the coarse solve's old limit, every leg constraining the union of pieces)."""
    from planner.manoeuvres import alley, alley_stages

    saved = alley_stages.COARSE_MAX_ITER, alley.necessary_failure, alley.PER_LEG_PIECES
    if not on:
        alley_stages.COARSE_MAX_ITER = _BEFORE_COARSE_MAX_ITER
        alley.necessary_failure = _never  # type: ignore[assignment]
        alley.PER_LEG_PIECES = False
    try:
        yield
    finally:
        alley_stages.COARSE_MAX_ITER, alley.necessary_failure, alley.PER_LEG_PIECES = saved


def _never(*_: Any) -> None:
    return None


def _timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t, time.process_time() - c


def failing_runs(repeats: int) -> dict[str, Any]:
    """Each failing task planned before and after, and dock-alley (median of ``repeats``)."""
    from planner.plan import plan
    from planner.settings import PlanSettings

    plan(_planner_task((-START[0], START[1], math.pi - START[2])),
         PlanSettings(manoeuvre="alley-dock"))  # builds the solvers outside the timing
    out: dict[str, Any] = {}
    for name, (start, apron, max_legs) in _FAILING.items():
        settings = PlanSettings(manoeuvre="alley-dock", end_hitch_deg=END_HITCH_DEG,
                                max_legs=max_legs)
        row = {}
        for when in ("before", "after"):
            runs = []
            with _measures(when == "after"):
                for _ in range(repeats if name == "dock-alley" else 1):
                    runs.append(_timed(lambda s=start, a=apron, st=settings:
                                       plan(_planner_task(s, a), st)))
            res = runs[-1][0]
            row[when] = {"status": res.status, "success": res.success,
                         "length_m": res.length_m, "iterations": res.iterations,
                         "wall_s": statistics.median(r[1] for r in runs),
                         "cpu_s": statistics.median(r[2] for r in runs),
                         "reason": res.reason}
        out[name] = row
    return out


def _print_failing(rows: dict[str, Any]) -> None:
    print("task              when    status       length m  iterations  wall s   CPU s  "
          "CPU/it ms")
    for name, row in rows.items():
        for when in ("before", "after"):
            r = row[when]
            per = 1e3 * r["cpu_s"] / r["iterations"] if r["iterations"] else math.nan
            print(f"{name:17s} {when:7s} {r['status']:12s} {r['length_m']:8.2f} "
                  f"{r['iterations']:11d} {r['wall_s']:7.2f} {r['cpu_s']:7.2f} {per:9.1f}")
        b, a = row["before"], row["after"]
        print(f"{'':17s} ratio after/before: wall {a['wall_s'] / b['wall_s']:.3f}, CPU "
              f"{a['cpu_s'] / b['cpu_s']:.3f}; after: {a['reason'][:150]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nodes", type=int, default=120, help="intervals per leg (reference)")
    ap.add_argument("--repeats", type=int, default=5, help="planner runs (median time)")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--apron-bisect", action="store_true",
                    help="also bisect the apron depth with the reference (slow)")
    ap.add_argument("--apron-range", type=float, nargs=2, default=(8.0, 36.0),
                    metavar=("LO", "HI"), help="bisection bracket: infeasible LO, feasible HI")
    ap.add_argument("--skip-planner", action="store_true",
                    help="only the reference (with --apron-bisect: only the bisection)")
    ap.add_argument("--legs", type=int, nargs="+", default=None, metavar="L",
                    help="only: one OCP iteration's cost by number of legs (e.g. 2 3 4)")
    ap.add_argument("--failing", action="store_true",
                    help="only: failing tasks and dock-alley before/after the fast failure")
    args = ap.parse_args()
    out: dict[str, Any] = {}
    if args.legs or args.failing:
        if args.legs:
            for when in ("before", "after"):
                with _measures(when == "after"):
                    out[f"legs_{when}"] = leg_iterations(args.legs)
                print(f"{when} (pieces {'per leg' if when == 'after' else 'union'}):")
                _print_legs(out[f"legs_{when}"])
        if args.failing:
            out["failing"] = failing_runs(args.repeats)
            _print_failing(out["failing"])
        if args.json:
            args.json.write_text(json.dumps(out, indent=2))
        return
    if args.apron_bisect and args.skip_planner:
        out["apron"] = apron_bisection(*args.apron_range, args.nodes)
        print(f"reference one-cusp minimum apron: {out['apron']['min_apron_depth_m']:.2f} m")
        if args.json:
            args.json.write_text(json.dumps(out, indent=2))
        return
    ref = reference(nodes=args.nodes)
    out["reference"] = {
        "status": ref["status"], "ok": ref["ok"], "length_m": ref["length_m"],
        "forward_m": ref["lengths"][0], "reverse_m": ref["lengths"][1],
        "time_s": ref["time_s"], "iterations": ref["iterations"],
        "clearance_m": ref["clearance_m"], "max_hitch_deg": ref["max_hitch_deg"],
        "nodes_per_leg": args.nodes}
    r = out["reference"]
    print(f"reference OCP ({args.nodes} intervals/leg): {r['status']}, "
          f"L = {r['length_m']:.2f} m (forward {r['forward_m']:.2f}, reverse {r['reverse_m']:.2f})"
          f", {r['time_s']:.2f} s, {r['iterations']} it; dense check: clearance "
          f"{r['clearance_m']:.3f} m, hitch {r['max_hitch_deg']:.1f}°, ok={r['ok']}")
    p = out["planner"] = planner_runs(args.repeats)
    legs = ", ".join(f"{leg['direction']} {leg['length_m']:.2f}" for leg in p["legs"])
    print(f"planner alley-dock: {p['status']}, L = {p['length_m']:.2f} m ({legs}), certified "
          f"clearance {p['clearance_m']:.3f} m, hitch {p['max_hitch_deg']:.1f}°; median "
          f"{p['median_wall_s']:.2f} s wall / {p['median_cpu_s']:.2f} s CPU over "
          f"{args.repeats} cold runs (solver built by a first plan of the mirrored task: "
          f"{p['mirrored_first_plan_s']:.1f} s, {p['mirrored_status']})")
    out["ratio_length"] = p["length_m"] / r["length_m"]
    out["ratio_time"] = p["median_wall_s"] / r["time_s"]
    print(f"ratios planner / reference: length {out['ratio_length']:.4f}, "
          f"time {out['ratio_time']:.3f}")
    if args.apron_bisect:
        out["apron"] = apron_bisection(*args.apron_range, args.nodes)
        print(f"reference one-cusp minimum apron: {out['apron']['min_apron_depth_m']:.2f} m")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
