"""The alley dock's two-leg arc-length OCP: forward to a free cusp, then reverse into the stall.

Each leg is written like the open-plane OCP (:mod:`planner.smooth_ocp`) in its direction of
travel: states x, y, φ (travel heading), z = k·R_min (k the path curvature in the travel
sense), ψ = θ0 − θ1 (hitch); input u = (dk/ds)/σ_leg; free length. The body heading is
θ0 = φ (forward) or φ + π (reverse) and the steering curvature κ0 = d·k, so the hitch obeys
ψ' = k − dθ1/ds with dθ1/ds from the shared model's hitch ODE
(:func:`vehicle.kinematics.trailer_heading_slope`). σ_leg is the sharpness the steering-rate
limit allows at that leg's speed, so the reverse leg may turn its curvature faster.

Links: the start pose, hitch and curvature are fixed; at the cusp the position, the body
heading (φ flips by π) and the hitch are continuous and the truck stands still; with
``cusp_steering="continuous"`` the steering curvature is continuous too (k_r = −k_f), with
``"at-rest"`` it may jump. The end: the trailer axle at the stop position, the trailer heading
the slot's, |ψ| <= the end hitch bound, z = 0 (the quintic chain ends straight).

Collision: separating lines, as in :mod:`planner.yard_ocp` (exact for convex pairs and smooth;
the module docstring there says why): for each node × body × constrained piece a line
(cos φ, sin φ)·p = β with every body corner ``req`` beyond it and every piece vertex behind.
Pieces are the yard's obstacles and the boundary's edges (segments); the planner chooses
which (:mod:`planner.alley`). The sizes are build-time (bucketed), the geometry, the end
target, the clearance and the vehicle are parameters: one build per process serves every task
of the same sizes (a :class:`planner.Planner` keeps it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from planner.ipopt_run import run_ipopt
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams

__all__ = ["AlleyOcp", "AlleySolution", "node_states"]

_NX = 5  # x, y, φ, z, ψ
_SCALARS = ("radius", "sig_f", "sig_r", "L0", "a", "L1", "tr_rear", "tr_front", "tr_half",
            "tl_rear", "tl_front", "tl_half", "req", "ax", "ay", "th_end", "w_smooth",
            "w_length")
_Q = {name: i for i, name in enumerate(_SCALARS)}
LEG_DIRECTIONS = (1.0, -1.0)


@dataclass(frozen=True)
class AlleySolution:
    """One solve: per leg the nodes ``(N+1, 5)`` (x, y, φ, z, ψ), inputs and length."""

    w: np.ndarray
    nodes: tuple[np.ndarray, np.ndarray]
    inputs: tuple[np.ndarray, np.ndarray]
    lengths: tuple[float, float]
    return_status: str
    solver_success: bool
    iterations: int
    solve_time_s: float


def _corners(x: Any, y: Any, heading: Any, rear: Any, front: Any, half: Any,
             cos: Any = ca.cos, sin: Any = ca.sin) -> list[tuple[Any, Any]]:
    c, s = cos(heading), sin(heading)
    return [(x + lon * c - lat * s, y + lon * s + lat * c)
            for lon, lat in ((-rear, -half), (front, -half), (front, half), (-rear, half))]


def node_states(nodes: np.ndarray, direction: float) -> np.ndarray:
    """States (x, y, θ0, θ1, 0) of the bodies at OCP nodes (x, y, φ, z, ψ) of a leg.

    φ is the heading of travel: on a reverse leg the tractor points the other way.
    """
    th0 = nodes[:, 2] + (0.0 if direction > 0 else math.pi)
    return np.column_stack([nodes[:, 0], nodes[:, 1], th0, th0 - nodes[:, 4],
                            np.zeros(nodes.shape[0])])


class AlleyOcp:
    """The two-leg OCP with ``intervals`` per leg and ``pieces`` pieces of ``vertices`` each.

    Parameters
    ----------
    intervals
        Arc-length intervals per leg.
    pieces, vertices
        Build-time sizes (unused pieces are far-away dummies).
    continuous
        True: steering curvature continuous at the cusp.
    max_iter
        IPOPT iteration limit.
    solver_options
        Extra ``nlpsol`` options.
    """

    def __init__(self, intervals: int, pieces: int, vertices: int, continuous: bool,
                 max_iter: int = 500, solver_options: Mapping[str, Any] | None = None,
                 half_planes: int = 4) -> None:
        n = self.n = int(intervals)
        k_obs = self.pieces = int(pieces)
        n_v = self.vertices = int(vertices)
        n_h = self.half_planes = int(half_planes)
        p = ca.SX.sym("p", len(_SCALARS) + 2 * k_obs * n_v + 3 * n_h)
        q = {name: p[i] for name, i in _Q.items()}
        verts = ca.reshape(p[len(_SCALARS):len(_SCALARS) + 2 * k_obs * n_v], 2, k_obs * n_v)
        planes = ca.reshape(p[len(_SCALARS) + 2 * k_obs * n_v:], 3, n_h)
        lengths = ca.vertcat(q["L0"], q["a"], q["L1"])
        xs, us, hs = ca.SX.sym("xs", _NX), ca.SX.sym("us"), ca.SX.sym("hs")
        steps = []
        for d, sig in zip(LEG_DIRECTIONS, (q["sig_f"], q["sig_r"]), strict=True):
            def f(st: Any, d: float = d, sig: Any = sig) -> Any:
                k = st[3] / q["radius"]
                th0 = st[2] + (0.0 if d > 0 else math.pi)
                slope = trailer_heading_slope(th0, th0 - st[4], d * k, d, lengths)
                return ca.vertcat(ca.cos(st[2]), ca.sin(st[2]), k, sig * q["radius"] * us,
                                  k - slope)

            k1 = f(xs)
            k2 = f(xs + 0.5 * hs * k1)
            k3 = f(xs + 0.5 * hs * k2)
            k4 = f(xs + hs * k3)
            steps.append(ca.Function("rk4", [xs, us, hs, p],
                                     [xs + hs / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)]))
        big_x = [ca.SX.sym(f"X{i}", _NX, n + 1) for i in range(2)]
        big_u = [ca.SX.sym(f"U{i}", n) for i in range(2)]
        lines = [ca.SX.sym(f"S{i}", 2, n * 2 * k_obs) for i in range(2)]
        total = ca.SX.sym("L", 2)
        g: list[Any] = []
        self._eq: list[int] = []
        for i in range(2):
            h = total[i] / n
            dyn = ca.horzcat(*[steps[i](big_x[i][:, k], big_u[i][k], h, p) - big_x[i][:, k + 1]
                               for k in range(n)])
            g.append(ca.vec(dyn))
        f_end = big_x[0][:, n]
        r_start = big_x[1][:, 0]
        link = [r_start[0] - f_end[0], r_start[1] - f_end[1], r_start[2] - f_end[2] - math.pi,
                r_start[4] - f_end[4]]
        if continuous:
            link.append(r_start[3] + f_end[3])
        end = big_x[1][:, n]
        th0 = end[2] + math.pi
        th1 = th0 - end[4]
        link += [end[0] + q["a"] * ca.cos(th0) - q["L1"] * ca.cos(th1) - q["ax"],
                 end[1] + q["a"] * ca.sin(th0) - q["L1"] * ca.sin(th1) - q["ay"],
                 th1 - q["th_end"]]
        g.append(ca.vertcat(*link))
        self.n_eq = sum(int(e.numel()) for e in g)
        col = [self._collision(big_x[i], lines[i], LEG_DIRECTIONS[i], q, verts, planes)
               for i in range(2)]
        g += col
        self.n_col = sum(int(c.numel()) for c in col)
        # J = w_length·L + w_smooth·∫(dκ/ds)² ds, as in the open-plane OCP (units 1/m³)
        cost = (q["w_length"] * (total[0] + total[1])
                + q["w_smooth"] * sum(total[i] / n * sig**2 * ca.sumsqr(big_u[i])
                                      for i, sig in enumerate((q["sig_f"], q["sig_r"]))))
        w = ca.vertcat(*[ca.vec(x) for x in big_x], *big_u, total, *[ca.vec(s) for s in lines])
        self.n_w = int(w.numel())
        opts: dict[str, Any] = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                                "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-7,
                                "ipopt.acceptable_tol": 1e-5, "ipopt.mu_strategy": "adaptive"}
        opts.update(dict(solver_options or {}))
        self._solver = ca.nlpsol("alley_ocp", "ipopt",
                                 {"x": w, "p": p, "f": cost, "g": ca.vertcat(*g)}, opts)

    def _collision(self, big_x: Any, lines: Any, d: float, q: dict[str, Any],
                   verts: Any, planes: Any) -> Any:
        """Separation constraints (>= 0) at nodes 1..N of one leg; half-planes
        (nx, ny, c): every corner keeps n·p <= c − req (boundary edges that support the
        drivable area, where a fixed line is exact)."""
        n, k_obs, n_v = self.n, self.pieces, self.vertices
        out = []
        for k in range(1, n + 1):
            x, y, phi, psi = big_x[0, k], big_x[1, k], big_x[2, k], big_x[4, k]
            th0 = phi + (0.0 if d > 0 else math.pi)
            th1 = th0 - psi
            kx, ky = x + q["a"] * ca.cos(th0), y + q["a"] * ca.sin(th0)
            ax, ay = kx - q["L1"] * ca.cos(th1), ky - q["L1"] * ca.sin(th1)
            bodies = (_corners(x, y, th0, q["tr_rear"], q["tr_front"], q["tr_half"]),
                      _corners(ax, ay, th1, q["tl_rear"], q["tl_front"], q["tl_half"]))
            for corners in bodies:
                for j in range(self.half_planes):
                    for cx, cy in corners:
                        out.append(planes[2, j] - q["req"] - planes[0, j] * cx
                                   - planes[1, j] * cy)
            for b, corners in enumerate(bodies):
                for j in range(k_obs):
                    c = ((k - 1) * 2 + b) * k_obs + j
                    nx, ny = ca.cos(lines[0, c]), ca.sin(lines[0, c])
                    beta = lines[1, c]
                    for cx, cy in corners:
                        out.append(nx * cx + ny * cy - beta - q["req"])
                    for v in range(n_v):
                        out.append(beta - nx * verts[0, j * n_v + v] - ny * verts[1, j * n_v + v])
        return ca.vertcat(*out)

    # ---------------------------------------------------------------- layout

    def unpack(self, w: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray,
                                             list[np.ndarray]]:
        """Nodes, inputs, lengths (2,) and lines ``(N, 2, K, 2)`` per leg."""
        n, k_obs = self.n, self.pieces
        nn = _NX * (n + 1)
        nodes = [w[i * nn:(i + 1) * nn].reshape(n + 1, _NX) for i in range(2)]
        off = 2 * nn
        inputs = [w[off:off + n], w[off + n:off + 2 * n]]
        off += 2 * n
        lengths = w[off:off + 2]
        off += 2
        m = 4 * n * k_obs
        lines = [w[off + i * m:off + (i + 1) * m].reshape(n, 2, k_obs, 2) for i in range(2)]
        return nodes, inputs, lengths, lines

    def pack(self, nodes: list[np.ndarray], inputs: list[np.ndarray], lengths: np.ndarray,
             lines: list[np.ndarray]) -> np.ndarray:
        """The decision vector from its parts (inverse of :meth:`unpack`)."""
        return np.concatenate([nodes[0].ravel(), nodes[1].ravel(), inputs[0], inputs[1],
                               np.asarray(lengths, dtype=float), lines[0].ravel(),
                               lines[1].ravel()])

    def parameters(self, vehicle: VehicleParams, radius: float, sigmas: tuple[float, float],
                   req: float, axle_end: np.ndarray, heading_end: float,
                   polygons: np.ndarray, planes: np.ndarray, w_length: float = 1.0,
                   w_smooth: float = 1.0) -> np.ndarray:
        """The parameter vector; ``polygons`` ``(K, V, 2)`` and ``planes`` ``(H, 3)``
        (unit normal, offset) in the OCP's frame."""
        kv = 2 * self.pieces * self.vertices
        p = np.zeros(len(_SCALARS) + kv + 3 * self.half_planes)
        vals = {"radius": radius, "sig_f": sigmas[0], "sig_r": sigmas[1],
                "L0": vehicle.tractor_wheelbase_m, "a": vehicle.coupling_offset_m,
                "L1": vehicle.trailer_wheelbase_m,
                "tr_rear": vehicle.tractor.rear_overhang_m, "tr_front": vehicle.tractor.front_m,
                "tr_half": vehicle.tractor.width_m / 2,
                "tl_rear": vehicle.trailer.rear_overhang_m, "tl_front": vehicle.trailer.front_m,
                "tl_half": vehicle.trailer.width_m / 2, "req": req,
                "ax": float(axle_end[0]), "ay": float(axle_end[1]), "th_end": heading_end,
                "w_smooth": w_smooth, "w_length": w_length}
        for name, v in vals.items():
            p[_Q[name]] = v
        p[len(_SCALARS):len(_SCALARS) + kv] = np.asarray(polygons, dtype=float).reshape(-1)
        p[len(_SCALARS) + kv:] = np.asarray(planes, dtype=float).reshape(-1)
        return p

    def solve(self, w0: np.ndarray, p: np.ndarray, start: np.ndarray, hitch_max: float,
              end_hitch: float, z_max: float, u_max: float) -> AlleySolution:
        """One IPOPT run. ``start`` = (x, y, φ, z, ψ) of the first node."""
        n = self.n
        inf = math.inf
        lo = [np.tile([-inf, -inf, -inf, -z_max, -hitch_max], (n + 1, 1)) for _ in range(2)]
        hi = [np.tile([inf, inf, inf, z_max, hitch_max], (n + 1, 1)) for _ in range(2)]
        lo[0][0] = hi[0][0] = start
        lo[1][n, 3] = hi[1][n, 3] = 0.0
        lo[1][n, 4], hi[1][n, 4] = -end_hitch, end_hitch
        n_lines = 8 * n * self.pieces
        lbx = np.concatenate([lo[0].ravel(), lo[1].ravel(), np.full(2 * n, -u_max), [1.0, 1.0],
                              np.full(n_lines, -inf)])
        ubx = np.concatenate([hi[0].ravel(), hi[1].ravel(), np.full(2 * n, u_max),
                              [400.0, 400.0], np.full(n_lines, inf)])
        lbg = np.zeros(self.n_eq + self.n_col)
        ubg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_col, inf)])
        run = run_ipopt(self._solver, x0=np.clip(w0, lbx, ubx), p=p, lbx=lbx, ubx=ubx,
                        lbg=lbg, ubg=ubg)
        nodes, inputs, lengths, _ = self.unpack(run.w)
        return AlleySolution(w=run.w, nodes=(nodes[0], nodes[1]),
                             inputs=(inputs[0], inputs[1]),
                             lengths=(float(lengths[0]), float(lengths[1])),
                             return_status=run.return_status, solver_success=run.success,
                             iterations=run.iterations, solve_time_s=run.time_s)
