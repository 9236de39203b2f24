"""The alley dock's arc-length OCP over all its legs: cusps chosen by the optimiser, the last
leg reversing into the stall.

Each leg is written like the open-plane OCP (:mod:`planner.ocp.smooth_ocp`) in its direction of
travel: states x, y, φ (travel heading), z = k·R_min (k the path curvature in the travel
sense), ψ = θ0 − θ1 (hitch); input u = (dk/ds)/σ_leg; free length. The body heading is
θ0 = φ (forward) or φ + π (reverse) and the steering curvature κ0 = d·k, so the hitch obeys
ψ' = k − dθ1/ds with dθ1/ds from the shared model's hitch ODE
(:func:`vehicle.kinematics.trailer_heading_slope`). σ_leg is the sharpness the steering-rate
limit allows at that leg's speed, so the reverse leg may turn its curvature faster.

Legs: :func:`leg_directions` (2: forward, reverse; 3: reverse, forward, reverse; 4: forward,
reverse, forward, reverse); one build per number of legs. Links: the start pose, hitch and
curvature are fixed; at each cusp the position, the body heading (φ flips by π) and the hitch
are continuous and the truck stands still; with
``cusp_steering="continuous"`` the steering curvature is continuous too (k_r = −k_f), with
``"at-rest"`` it may jump. The end: the trailer axle at the stop position, the trailer heading
the slot's, |ψ| <= the end hitch bound, z = 0 (the quintic chain ends straight).

Collision: separating lines, as in :mod:`planner.ocp.yard_ocp` (exact for convex pairs and smooth;
the module docstring there says why): for each node × body × constrained piece a line
(cos φ, sin φ)·p = β with every body corner ``req`` beyond it and every piece vertex behind.
Pieces are the yard's obstacles and the boundary's edges (segments); the planner chooses
which, per leg (:mod:`planner.manoeuvres.alley`): the collision rows are most of the KKT system
that IPOPT factorises each iteration, and a leg far from a piece (the forward leg down the aisle, a
pull-up) need not carry its lines. The sizes are build-time (bucketed), the geometry, the end
target, the clearance and the vehicle are parameters: one build per process serves every task
of the same sizes (a :class:`planner.Planner` keeps it).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from planner.ocp.ipopt_run import run_ipopt
from planner.ocp.nlp_cache import cached_nlpsol
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams

__all__ = ["AlleyOcp", "AlleySolution", "Seed", "leg_directions", "node_states",
           "remaining_directions"]

_NX = 5  # x, y, φ, z, ψ
_SCALARS = ("radius", "sig_f", "sig_r", "L0", "a", "L1", "tr_rear", "tr_front", "tr_half",
            "tl_rear", "tl_front", "tl_half", "req", "ax", "ay", "th_end", "w_smooth",
            "w_length")
_Q = {name: i for i, name in enumerate(_SCALARS)}
MIN_LEG_M = 1.0
"""Shortest leg (m): a cusp needs the truck to have moved."""
MAX_LEG_M = 400.0


@dataclass(frozen=True)
class Seed:
    """Where an alley-dock OCP starts: per leg its nodes ``(N+1, 5)`` (x, y, φ, z, ψ) in the
    frame with the start at the origin, its inputs ``(N,)`` and its length, and the legs'
    directions.

    The shape of the manoeuvre (how many legs, which way each is driven, where the cusps are,
    the trailer's angle there) is decided by the seed; the OCP refines the numbers. It need
    not be feasible.
    """

    nodes: list[np.ndarray]
    inputs: list[np.ndarray]
    lengths: np.ndarray
    directions: tuple[float, ...]
    """+1 forward, −1 reverse, per leg (:func:`leg_directions` of the number of legs)."""
    source: str = "hand"
    """Which seed source made it (``"hand"``: the geometric seeds; ``"coarse"``, ``"fewer"``:
    the planner's own restarts; ``"remaining"``: a plan's legs left at a cusp)."""
    solved: bool = False
    """The seed is a solution on the fine grid already (a plan's remaining legs): the coarse
    solve, which does a hand seed's global work, is skipped."""
    separated: bool = False
    """The seed's bodies keep clear of the yard at its nodes (a search path): its separating
    lines are the best separating axes (as for a solution), not the centroid directions."""


@dataclass(frozen=True)
class AlleySolution:
    """One solve: per leg the nodes ``(N+1, 5)`` (x, y, φ, z, ψ), inputs and length."""

    w: np.ndarray
    directions: tuple[float, ...]
    """+1 forward, −1 reverse, per leg."""
    nodes: tuple[np.ndarray, ...]
    inputs: tuple[np.ndarray, ...]
    lengths: tuple[float, ...]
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


def leg_directions(legs: int) -> tuple[float, ...]:
    """Directions (+1 forward, −1 reverse) of an alley dock with ``legs`` legs.

    The last leg reverses into the stall and the directions alternate before it, so the
    truck stops at every joint: 2 legs forward, reverse; 3 legs reverse, forward, reverse (a
    backing start, for a truck too close to the stall or to the wall ahead); 4 legs forward,
    reverse, forward, reverse (a pull-up: the first reverse sets the trailer's angle, the
    forward leg straightens the tractor in front of it).
    """
    if int(legs) < 2:
        raise ValueError(f"an alley dock has at least 2 legs, got {legs}")
    return remaining_directions(legs)


def remaining_directions(legs: int) -> tuple[float, ...]:
    """Directions of the last ``legs`` legs of an alley dock (>= 1): what is left to drive
    from a cusp, alternating and ending reversing (one leg: the reverse into the stall)."""
    if int(legs) < 1:
        raise ValueError(f"at least the reverse leg remains, got {legs} legs")
    return tuple(-1.0 if (int(legs) - 1 - i) % 2 == 0 else 1.0 for i in range(int(legs)))


def _rk4_step(d: float, q: dict[str, Any], p: Any) -> ca.Function:
    """One RK4 step in arc length of a leg of direction ``d`` (state, input, step, p)."""
    xs, us, hs = ca.SX.sym("xs", _NX), ca.SX.sym("us"), ca.SX.sym("hs")
    lengths = ca.vertcat(q["L0"], q["a"], q["L1"])
    sig = q["sig_f"] if d > 0 else q["sig_r"]

    def f(st: Any) -> Any:
        k = st[3] / q["radius"]
        th0 = st[2] + (0.0 if d > 0 else math.pi)
        slope = trailer_heading_slope(th0, th0 - st[4], d * k, d, lengths)
        return ca.vertcat(ca.cos(st[2]), ca.sin(st[2]), k, sig * q["radius"] * us, k - slope)

    k1 = f(xs)
    k2 = f(xs + 0.5 * hs * k1)
    k3 = f(xs + 0.5 * hs * k2)
    k4 = f(xs + hs * k3)
    return ca.Function("rk4", [xs, us, hs, p], [xs + hs / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)])


def _links(big_x: list[Any], continuous: bool) -> list[Any]:
    """Cusps: position, body heading (φ flips by π) and hitch continuous; the steering
    curvature κ0 = d·k too when ``continuous`` (d flips, so k_next = −k_prev)."""
    out: list[Any] = []
    n = big_x[0].shape[1] - 1
    for prev, nxt in itertools.pairwise(big_x):
        a, b = prev[:, n], nxt[:, 0]
        out += [b[0] - a[0], b[1] - a[1], b[2] - a[2] - math.pi, b[4] - a[4]]
        if continuous:
            out.append(b[3] + a[3])
    return out


def _end(last: Any, q: dict[str, Any]) -> list[Any]:
    """The last (reverse) leg's end: trailer axle at (ax, ay), trailer heading th_end."""
    end = last[:, last.shape[1] - 1]
    th0 = end[2] + math.pi
    th1 = th0 - end[4]
    return [end[0] + q["a"] * ca.cos(th0) - q["L1"] * ca.cos(th1) - q["ax"],
            end[1] + q["a"] * ca.sin(th0) - q["L1"] * ca.sin(th1) - q["ay"],
            th1 - q["th_end"]]


class AlleyOcp:
    """The OCP of ``legs`` legs with ``intervals`` each and ``pieces`` pieces of ``vertices``.

    Parameters
    ----------
    intervals
        Arc-length intervals per leg.
    pieces, vertices
        Build-time sizes: pieces per leg (a tuple, one per leg; an int: the same for every
        leg; unused pieces are far-away dummies) and vertices per piece.
    continuous
        True: steering curvature continuous at the cusp.
    max_iter
        IPOPT iteration limit.
    solver_options
        Extra ``nlpsol`` options.
    half_planes
        Build-time number of fixed half-planes (supporting boundary edges).
    legs
        Number of legs (>= 1), directions from :func:`remaining_directions` (a whole alley
        dock has >= 2, :func:`leg_directions`; one leg is the reverse left at its last cusp).
    """

    def __init__(self, intervals: int, pieces: int | tuple[int, ...], vertices: int,
                 continuous: bool,
                 max_iter: int = 500, solver_options: Mapping[str, Any] | None = None,
                 half_planes: int = 4, legs: int = 2) -> None:
        n = self.n = int(intervals)
        self.directions = remaining_directions(legs)
        n_legs = len(self.directions)
        ks = self.pieces = ((int(pieces),) * n_legs if isinstance(pieces, int | np.integer)
                            else tuple(int(k) for k in pieces))
        if len(ks) != n_legs:
            raise ValueError(f"pieces: one count per leg ({n_legs}), got {pieces}")
        self.vertices = int(vertices)
        self.half_planes = int(half_planes)
        opts: dict[str, Any] = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                                "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-7,
                                "ipopt.acceptable_tol": 1e-5, "ipopt.mu_strategy": "adaptive"}
        opts.update(dict(solver_options or {}))
        key = [n, ks, self.vertices, bool(continuous), self.half_planes, n_legs]
        self._solver, sizes = cached_nlpsol(
            "alley_ocp", key, lambda: self._problem(bool(continuous)), opts)
        self.n_eq, self.n_col, self.n_w = sizes["n_eq"], sizes["n_col"], sizes["n_w"]

    def _problem(self, continuous: bool) -> tuple[dict[str, Any], dict[str, int]]:
        """The NLP's expressions (x, p, f, g) and its sizes (n_eq, n_col, n_w)."""
        n, ks, n_v, n_h = self.n, self.pieces, self.vertices, self.half_planes
        n_legs = len(self.directions)
        kv = 2 * n_v * sum(ks)
        p = ca.SX.sym("p", len(_SCALARS) + kv + 3 * n_h)
        q = {name: p[i] for name, i in _Q.items()}
        starts = np.cumsum((0, *ks))
        verts = [ca.reshape(p[len(_SCALARS) + 2 * n_v * starts[i]:
                              len(_SCALARS) + 2 * n_v * starts[i + 1]], 2, ks[i] * n_v)
                 for i in range(n_legs)]
        planes = ca.reshape(p[len(_SCALARS) + kv:], 3, n_h)
        steps = {d: _rk4_step(d, q, p) for d in (1.0, -1.0)}
        big_x = [ca.SX.sym(f"X{i}", _NX, n + 1) for i in range(n_legs)]
        big_u = [ca.SX.sym(f"U{i}", n) for i in range(n_legs)]
        lines = [ca.SX.sym(f"S{i}", 2, n * 2 * ks[i]) for i in range(n_legs)]
        total = ca.SX.sym("L", n_legs)
        g: list[Any] = []
        for i, d in enumerate(self.directions):
            h = total[i] / n
            dyn = ca.horzcat(*[steps[d](big_x[i][:, k], big_u[i][k], h, p) - big_x[i][:, k + 1]
                               for k in range(n)])
            g.append(ca.vec(dyn))
        g.append(ca.vertcat(*_links(big_x, continuous), *_end(big_x[-1], q)))
        n_eq = sum(int(e.numel()) for e in g)
        col = [self._collision(big_x[i], lines[i], d, q, verts[i], planes, ks[i])
               for i, d in enumerate(self.directions)]
        g += col
        # J = w_length·L + w_smooth·∫(dκ/ds)² ds, as in the open-plane OCP (units 1/m³)
        sig = {1.0: q["sig_f"], -1.0: q["sig_r"]}
        cost = (q["w_length"] * ca.sum1(total)
                + q["w_smooth"] * sum(total[i] / n * sig[d]**2 * ca.sumsqr(big_u[i])
                                      for i, d in enumerate(self.directions)))
        w = ca.vertcat(*[ca.vec(x) for x in big_x], *big_u, total, *[ca.vec(s) for s in lines])
        sizes = {"n_eq": n_eq, "n_col": sum(int(c.numel()) for c in col),
                 "n_w": int(w.numel())}
        return {"x": w, "p": p, "f": cost, "g": ca.vertcat(*g)}, sizes

    def _collision(self, big_x: Any, lines: Any, d: float, q: dict[str, Any],
                   verts: Any, planes: Any, k_obs: int) -> Any:
        """Separation constraints (>= 0) at nodes 1..N of one leg from its ``k_obs`` pieces;
        half-planes (nx, ny, c): every corner keeps n·p <= c − req (boundary edges that
        support the drivable area, where a fixed line is exact)."""
        n, n_v = self.n, self.vertices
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
        """Nodes, inputs, lengths (legs,) and lines ``(N, 2, K_leg, 2)`` per leg."""
        n, ks, m = self.n, self.pieces, len(self.directions)
        nn = _NX * (n + 1)
        nodes = [w[i * nn:(i + 1) * nn].reshape(n + 1, _NX) for i in range(m)]
        off = m * nn
        inputs = [w[off + i * n:off + (i + 1) * n] for i in range(m)]
        off += m * n
        lengths = w[off:off + m]
        off += m
        lines = []
        for k in ks:
            lines.append(w[off:off + 4 * n * k].reshape(n, 2, k, 2))
            off += 4 * n * k
        return nodes, inputs, lengths, lines

    def pack(self, nodes: list[np.ndarray], inputs: list[np.ndarray], lengths: np.ndarray,
             lines: list[np.ndarray]) -> np.ndarray:
        """The decision vector from its parts (inverse of :meth:`unpack`)."""
        return np.concatenate([*(x.ravel() for x in nodes), *inputs,
                               np.asarray(lengths, dtype=float), *(s.ravel() for s in lines)])

    def parameters(self, vehicle: VehicleParams, radius: float, sigmas: tuple[float, float],
                   req: float, axle_end: np.ndarray, heading_end: float,
                   polygons: list[np.ndarray], planes: np.ndarray, w_length: float = 1.0,
                   w_smooth: float = 1.0) -> np.ndarray:
        """The parameter vector; ``polygons`` per leg ``(K_leg, V, 2)`` and ``planes``
        ``(H, 3)`` (unit normal, offset) in the OCP's frame."""
        kv = 2 * sum(self.pieces) * self.vertices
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
        p[len(_SCALARS):len(_SCALARS) + kv] = np.concatenate(
            [np.asarray(pg, dtype=float).reshape(-1) for pg in polygons] + [np.zeros(0)])
        p[len(_SCALARS) + kv:] = np.asarray(planes, dtype=float).reshape(-1)
        return p

    def solve(self, w0: np.ndarray, p: np.ndarray, start: np.ndarray, hitch_max: float,
              end_hitch: float, z_max: float, u_max: float) -> AlleySolution:
        """One IPOPT run. ``start`` = (x, y, φ, z, ψ) of the first node (φ the first leg's
        heading of travel)."""
        n, m = self.n, len(self.directions)
        inf = math.inf
        lo = [np.tile([-inf, -inf, -inf, -z_max, -hitch_max], (n + 1, 1)) for _ in range(m)]
        hi = [np.tile([inf, inf, inf, z_max, hitch_max], (n + 1, 1)) for _ in range(m)]
        lo[0][0] = hi[0][0] = start
        lo[-1][n, 3] = hi[-1][n, 3] = 0.0
        lo[-1][n, 4], hi[-1][n, 4] = -end_hitch, end_hitch
        n_lines = 4 * n * sum(self.pieces)
        lbx = np.concatenate([*(x.ravel() for x in lo), np.full(m * n, -u_max),
                              np.full(m, MIN_LEG_M), np.full(n_lines, -inf)])
        ubx = np.concatenate([*(x.ravel() for x in hi), np.full(m * n, u_max),
                              np.full(m, MAX_LEG_M), np.full(n_lines, inf)])
        lbg = np.zeros(self.n_eq + self.n_col)
        ubg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_col, inf)])
        run = run_ipopt(self._solver, x0=np.clip(w0, lbx, ubx), p=p, lbx=lbx, ubx=ubx,
                        lbg=lbg, ubg=ubg)
        nodes, inputs, lengths, _ = self.unpack(run.w)
        return AlleySolution(w=run.w, directions=self.directions, nodes=tuple(nodes),
                             inputs=tuple(inputs), lengths=tuple(float(x) for x in lengths),
                             return_status=run.return_status, solver_success=run.success,
                             iterations=run.iterations, solve_time_s=run.time_s)

