"""The NMPC's formulation: model, cost, constraints, horizon and parameters, apart from any solver.

A multiple-shooting optimal control problem on the shared vehicle model
(:mod:`vehicle.kinematics`). Decision variables, stage-ordered:
``w = (x_0, u_0, x_1, u_1, ..., x_N)`` with states ``x = (x, y, θ0, θ1, δ)`` and inputs
``u = (v, δ̇)``. The cost is a weighted sum of squared residuals (so a Gauss-Newton Hessian
is exact up to the residuals' curvature)::

    Σ_{k=1}^{N-1} |e_k|²_{Q_p} + |e_N|²_{Q_t} + Σ_{k=0}^{N-1} |u_k − u_ref,k|²_{R_p}
        + |u_{N-1} − u_ref,N-1|²_{R_t}

where ``e`` stacks the tractor rear axle's longitudinal/lateral error in the reference
frame, its heading error, the same three for the trailer axle, the hitch error and the
steering error, and the input residual stacks speed error, steering rate and the speed change
per step (acceleration). Constraints, by name:

* ``initial``: x_0 = measured state;
* ``dynamics``: x_{k+1} = F(x_k, u_k; L0, a, L1) (RK4 of :mod:`vehicle.kinematics`);
* ``hitch``: |θ0 − θ1| <= ψ_max at k = 1..N;
* ``accel``: |v_k − v_{k−1}| <= a_max dt (v_{−1}: the speed applied last step);
* ``clearance``: at k = 1..N, for each body and each of its ``clearance_pieces`` line slots,
  every corner p of the body's rectangle keeps n·p − offset + s >= 0, with the line (n,
  offset) a parameter chosen per step from the predicted motion (the previous solution
  shifted; the reference on a phase's first step, :mod:`tracker.keep_clear`) and
  s >= 0 a slack shared by the four corners, priced ρ s in the cost (at the last stage
  ``clearance_terminal_factor`` ρ s, beside the terminal weights; an exact ℓ1 penalty:
  the constraint holds whenever it can, and the QP is never infeasible); the row also asks
  for the motion to the next stage, τ_k |v_{k−1}| with the parameter τ_k (``travel``, per
  stage and body: half the farthest body point's travel per metre and step, so that the
  distance holds between the stages too, :mod:`tracker.keep_clear`; 0: at the stages only);
* bounds: |δ| <= δ_max, |δ̇| <= δ̇_max, v within the phase's direction and speed limit.

Everything that changes from step to step is a parameter (one flat vector ``p``, slices in
:attr:`Formulation.slices`): the measured state, the last speed, the reference window, the
phase's weights, the vehicle's lengths (L0, a, L1) — so an online estimate of the trailer
length changes the model without a rebuild — and the separating lines. The slacks follow the
stages in ``w``: ``w = (x_0, u_0, ..., x_N, s)``. Solver backends (:mod:`tracker.backends`) take
this problem and solve it.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from tracker.buffered import Buffered
from tracker.keep_clear import BODIES, INACTIVE_LINE
from tracker.samples import RefWindow
from tracker.settings import PHASES, TrackerSettings
from vehicle.kinematics import NU, NX, step_function
from vehicle.params import BodyOutline, Limits, VehicleParams

N_STATE_ERR = 8
"""Residuals per stage: lon, lat, heading (tractor), lon, lat, heading (trailer), hitch, steer."""
N_INPUT_ERR = 3
"""Residuals per input: speed error, steering rate, acceleration."""
SLACK_QUADRATIC = 0.1
"""The slacks' quadratic cost is (SLACK_QUADRATIC² ρ) s², beside the linear ρ s."""


class Formulation:
    """The NMPC's optimal control problem, built once (symbols, bounds, parameter layout).

    Parameters
    ----------
    params
        The controller's model of the vehicle (its nominal lengths are the default of the
        ``lengths`` parameter).
    settings
        Horizon, step, substeps and weights.
    limits
        The limits kept (bounds of w and of the hitch and acceleration constraints).
    """

    def __init__(self, params: VehicleParams, settings: TrackerSettings, limits: Limits) -> None:
        self.params, self.settings, self.limits = params, settings, limits
        self.N = N = settings.horizon
        self.dt = settings.dt_s
        self.speed_limits = {"forward": (0.0, limits.forward_speed_mps),
                             "straighten": (0.0, limits.forward_speed_mps),
                             "reverse": (-limits.reverse_speed_mps, 0.0)}
        """Each phase's bounds of the speed input [m/s]."""
        self.F = step_function(None, self.dt, settings.rk4_substeps)
        """The prediction model ``F(x, u, lengths) -> x_next``."""
        self.n_pieces = M = settings.clearance_pieces
        self.n_lines = N * len(BODIES) * M
        """Separating lines (= slacks) over the horizon."""
        self.w_slack = NX * (N + 1) + NU * N
        """Offset of the slacks in w."""
        self.nw = self.w_slack + self.n_lines
        self.ix = np.array([[k * (NX + NU) + i for i in range(NX)] for k in range(N + 1)])
        """Indices of x_k in w, (N+1, 5)."""
        self.iu = np.array([[k * (NX + NU) + NX + i for i in range(NU)] for k in range(N)])
        """Indices of u_k in w, (N, 2)."""
        self.islack = (self.w_slack + np.arange(self.n_lines)).reshape(N, len(BODIES), M)
        """Indices of the slacks in w, (N, 2, pieces): stage k+1, body, line slot."""
        layout = [("x0", NX), ("v_prev", 1), ("tractor", 3 * (N + 1)), ("trailer", 3 * (N + 1)),
                  ("hitch", N + 1), ("steer", N + 1), ("speed", N), ("Qp", N_STATE_ERR),
                  ("Rp", N_INPUT_ERR), ("Qt", N_STATE_ERR), ("Rt", N_INPUT_ERR),
                  ("lengths", 3), ("lines", 3 * self.n_lines), ("travel", N * len(BODIES))]
        self.slices: dict[str, slice] = {}
        """Each parameter's slice of p."""
        start = 0
        for name, size in layout:
            self.slices[name] = slice(start, start + size)
            start += size
        self.n_params = start
        self.w = ca.SX.sym("w", self.nw)
        self.p = ca.SX.sym("p", start)
        self.residuals = self._residuals()
        """The cost's residual vector r (cost = |r|²)."""
        self.g, self.lbg, self.ubg, self.constraint_groups = self._constraints()
        self.lbx, self.ubx = self._base_bounds()
        self.linear_cost = np.zeros(self.nw)
        """c of the cost's linear part c·w: the slacks' ℓ1 price."""
        self.linear_cost[self.w_slack:] = settings.clearance_penalty
        # The terminal weights are an order above the stage weights: at the horizon's end the
        # tracking error's price can exceed ρ, and the ℓ1 penalty is exact only above it.
        self.linear_cost[self.islack[-1].ravel()] *= settings.clearance_terminal_factor
        self.objective = ca.sumsqr(self.residuals) + ca.dot(ca.DM(self.linear_cost), self.w)
        self.cost = ca.Function("cost", [self.w, self.p], [self.objective])
        self.g_function = ca.Function("g", [self.w, self.p], [self.g])
        self.sqrt_weights = {}
        """Square roots of each phase's weights, in the parameter layout (Qp, Rp, Qt, Rt)."""
        for ph in PHASES:
            wts = settings.weights.for_phase(ph)
            self.sqrt_weights[ph] = np.concatenate(
                [np.sqrt(wts.Q_p.as_tuple()), np.sqrt(wts.R_p.as_tuple()),
                 np.sqrt(wts.Q_t.as_tuple()), np.sqrt(wts.R_t.as_tuple())])
        self._model = Buffered(self.F)  # the warm start's rollouts, in place
        self._phase_bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------------ the problem
    def _par(self, name: str) -> ca.SX:
        return self.p[self.slices[name]]

    def _stage(self, k: int) -> ca.SX:
        return self.w[self.ix[k].tolist()]

    def _input(self, k: int) -> ca.SX:
        return self.w[self.iu[k].tolist()]

    def _state_err(self, k: int) -> ca.SX:
        N, par = self.N, self._par
        tractor = ca.reshape(par("tractor"), 3, N + 1)
        trailer = ca.reshape(par("trailer"), 3, N + 1)
        lengths = par("lengths")
        a, L1 = lengths[1], lengths[2]
        xk = self._stage(k)
        th0, th1 = xk[2], xk[3]
        ax = xk[0] + a * ca.cos(th0) - L1 * ca.cos(th1)
        ay = xk[1] + a * ca.sin(th0) - L1 * ca.sin(th1)
        errs = []
        for (px, py, th), ref in (((xk[0], xk[1], th0), tractor[:, k]),
                                  ((ax, ay, th1), trailer[:, k])):
            c, sn = ca.cos(ref[2]), ca.sin(ref[2])
            dx, dy = px - ref[0], py - ref[1]
            errs += [c * dx + sn * dy, -sn * dx + c * dy, th - ref[2]]
        errs += [th0 - th1 - par("hitch")[k], xk[4] - par("steer")[k]]
        return ca.vertcat(*errs)

    def _speed_before(self, k: int) -> ca.SX:
        return self._par("v_prev") if k == 0 else self._input(k - 1)[0]

    def _input_err(self, k: int) -> ca.SX:
        u = self._input(k)
        return ca.vertcat(u[0] - self._par("speed")[k], u[1],
                          (u[0] - self._speed_before(k)) / self.dt)

    def _residuals(self) -> ca.SX:
        # The weights enter as their square roots (packed numerically): sqrt at 0 has no
        # derivative, and the residual form is what Gauss-Newton needs.
        N, par = self.N, self._par
        res = [par("Qp") * self._state_err(k) for k in range(1, N)]
        res.append(par("Qt") * self._state_err(N))
        res += [par("Rp") * self._input_err(k) for k in range(N)]
        res.append(par("Rt") * self._input_err(N - 1))
        # A small quadratic term on the slacks beside their linear price: it keeps the QP's
        # Hessian regular in them (qrqp needs that) and leaves the ℓ1 penalty exact.
        slack_scale = math.sqrt(self.settings.clearance_penalty) * SLACK_QUADRATIC
        res.append(slack_scale * self.w[self.w_slack:])
        return ca.vertcat(*res)

    def _constraints(self) -> tuple[ca.SX, np.ndarray, np.ndarray, dict[str, slice]]:
        """g, its bounds and the rows of each named group."""
        lengths = self._par("lengths")
        groups: dict[str, list[ca.SX]] = {"initial": [self._stage(0) - self._par("x0")],
                                          "dynamics": [], "hitch": [], "accel": [],
                                          "clearance": self._clearance_rows()}
        for k in range(self.N):
            nxt = self._stage(k + 1)
            groups["dynamics"].append(nxt - self.F(self._stage(k), self._input(k), lengths))
            groups["hitch"].append(nxt[2] - nxt[3])
            groups["accel"].append(self._input(k)[0] - self._speed_before(k))
        hitch, accel = self.limits.max_hitch_rad, self.limits.accel_mps2 * self.dt
        bound = {"initial": (0.0, 0.0), "dynamics": (0.0, 0.0), "hitch": (-hitch, hitch),
                 "accel": (-accel, accel), "clearance": (0.0, np.inf)}
        parts, lbg, ubg, rows, row = [], [], [], {}, 0
        for name, items in groups.items():
            expr = ca.vertcat(*items) if items else ca.SX(0, 1)
            n = expr.shape[0]
            rows[name] = slice(row, row + n)
            row += n
            parts.append(expr)
            lbg.append(np.full(n, bound[name][0]))
            ubg.append(np.full(n, bound[name][1]))
        return ca.vertcat(*parts), np.concatenate(lbg), np.concatenate(ubg), rows

    def _corners(self, k: int) -> list[list[tuple[ca.SX, ca.SX]]]:
        """Corners of both bodies' rectangles at stage k (tractor, trailer), symbolic."""
        xk, lengths = self._stage(k), self._par("lengths")
        a, L1 = lengths[1], lengths[2]
        th0, th1 = xk[2], xk[3]
        axle = (xk[0] + a * ca.cos(th0) - L1 * ca.cos(th1),
                xk[1] + a * ca.sin(th0) - L1 * ca.sin(th1))
        return [_rectangle(self.params.tractor, (xk[0], xk[1]), th0),
                _rectangle(self.params.trailer, axle, th1)]

    def _clearance_rows(self) -> list[ca.SX]:
        """n·p − offset − τ v_{k−1} + s per stage k = 1..N, body, line slot and corner (τ
        carries the phase's direction, so τ v_{k−1} = |τ| |v_{k−1}|)."""
        lines = ca.reshape(self._par("lines"), 3, self.n_lines)
        travel = self._par("travel")
        rows = []
        for k in range(1, self.N + 1):
            speed = self._input(k - 1)[0]
            for b, corners in enumerate(self._corners(k)):
                between = travel[(k - 1) * len(BODIES) + b] * speed
                for m in range(self.n_pieces):
                    i = int(self.islack[k - 1, b, m])
                    j = i - self.w_slack
                    nx, ny, offset = lines[0, j], lines[1, j], lines[2, j]
                    rows += [nx * px + ny * py - offset - between + self.w[i]
                             for px, py in corners]
        return rows

    def _base_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of w without the speed (set per phase)."""
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        dmax, rate = self.limits.max_steer_rad, self.limits.max_steer_rate_radps
        lbx[self.ix[1:, 4]], ubx[self.ix[1:, 4]] = -dmax, dmax
        lbx[self.iu[:, 1]], ubx[self.iu[:, 1]] = -rate, rate
        lbx[self.w_slack:] = 0.0
        return lbx, ubx

    def nlp(self) -> dict[str, ca.SX]:
        """The problem as CasADi's ``nlpsol`` takes it."""
        return {"x": self.w, "p": self.p, "f": self.objective, "g": self.g}

    # ------------------------------------------------------------------ numbers
    def bounds(self, phase: str) -> tuple[np.ndarray, np.ndarray]:
        """The phase's bounds of w (read only, built once per phase)."""
        cached = self._phase_bounds.get(phase)
        if cached is not None:
            return cached
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        lbx[self.iu[:, 0]], ubx[self.iu[:, 0]] = self.speed_limits[phase]
        for arr in (lbx, ubx):
            arr.flags.writeable = False
        self._phase_bounds[phase] = (lbx, ubx)
        return lbx, ubx

    def pack(self, p: np.ndarray, x0: np.ndarray, v_prev: float, ref: RefWindow, phase: str,
             lengths: np.ndarray, lines: np.ndarray | None = None,
             travel: np.ndarray | None = None) -> np.ndarray:
        """Write the step's parameters into ``p`` (rewritten in full); ``p``. ``lines``:
        (N, 2, pieces, 3) separating lines (:mod:`tracker.keep_clear`), None: all inactive.
        ``travel``: (N, 2) each stage's and body's allowance per m/s of the speed into it
        (:meth:`tracker.keep_clear.KeepClear.travel`, >= 0; the phase's direction is applied
        here), None: zero (the lines kept at the stages only)."""
        sl, n1 = self.slices, self.N + 1
        p[sl["x0"]] = x0
        p[sl["v_prev"]] = v_prev
        for name, arr, i in (("tractor", ref.tractor, 2), ("trailer", ref.trailer, 3)):
            block = p[sl[name]].reshape(n1, 3)  # a view: stage-major (x, y, heading)
            block[:] = arr
            # Unwrap the reference headings onto the measured ones (errors are plain
            # differences). (Python's round, like numpy's, rounds halves to even.)
            block[:, 2] += 2 * math.pi * round((float(x0[i]) - float(block[0, 2]))
                                               / (2 * math.pi))
        p[sl["hitch"]], p[sl["steer"]], p[sl["speed"]] = ref.hitch, ref.steer, ref.speed
        p[sl["Qp"].start:sl["Rt"].stop] = self.sqrt_weights[phase]
        p[sl["lengths"]] = lengths
        block = p[sl["lines"]].reshape(-1, 3)
        block[:] = INACTIVE_LINE if lines is None else np.asarray(lines).reshape(-1, 3)
        if travel is None:
            p[sl["travel"]] = 0.0
        else:
            direction = -1.0 if self.speed_limits[phase][1] <= 0.0 else 1.0
            p[sl["travel"]] = direction * np.asarray(travel, dtype=float).reshape(-1)
        return p

    def use_model(self, fun: ca.Function) -> None:
        """Roll the warm start out with ``fun`` (e.g. the compiled ``F``: same answers)."""
        self._model = Buffered(fun)

    def model_step(self, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
        """One step of the prediction model with the lengths in ``p``, in place."""
        xin, uin, lin = self._model.inputs.values()
        xin[:], uin[:], lin[:] = x, u, p[self.slices["lengths"]]
        self._model()
        return next(iter(self._model.outputs.values())).copy()

    def initial_guess(self, p: np.ndarray) -> np.ndarray:
        """The model rolled forward from x0 at the reference speeds, wheels held."""
        w = np.zeros(self.nw)
        xk = p[self.slices["x0"]].copy()
        speed = p[self.slices["speed"]]
        for k in range(self.N):
            uk = np.array([speed[k], 0.0])
            w[self.ix[k]], w[self.iu[k]] = xk, uk
            xk = self.model_step(xk, uk, p)
        w[self.ix[self.N]] = xk
        return w

    def shifted(self, w: np.ndarray, p: np.ndarray, steps: int = 1) -> np.ndarray:
        """The plan moved ``steps`` steps ahead, its tail extended by holding the last input."""
        # Stage-ordered w = (x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N): one shift moves every
        # block one stage ahead, keeps u_{N-1} and appends F(x_N, u_{N-1}).
        # The slacks start at zero: a warm start assumes every line kept.
        size, last = NX + NU, self.N * (NX + NU)
        out = w.copy()
        for _ in range(steps):
            src = out.copy()
            out[:last - size] = src[size:last]
            out[last - size:last - NU] = src[last:last + NX]
            out[last:last + NX] = self.model_step(src[last:last + NX], src[last - NU:last], p)
        out[self.w_slack:] = 0.0
        return out

    def warm_start(self, w_prev: np.ndarray | None, p: np.ndarray, lbx: np.ndarray,
                   ubx: np.ndarray) -> np.ndarray:
        """The solve's start: ``w_prev`` shifted (None: :meth:`initial_guess`), x_0 the
        measured state, kept inside the bounds (the phase's speed sign may have changed)."""
        guess = self.initial_guess(p) if w_prev is None else self.shifted(w_prev, p)
        guess[self.ix[0]] = p[self.slices["x0"]]
        return np.clip(guess, lbx, ubx)

    def shift_multipliers(self, lam_x: np.ndarray,
                          lam_g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Multipliers moved one stage ahead, like the primal plan (last stage repeated)."""
        lx = lam_x.copy()
        lx[self.ix[:-1]], lx[self.iu[:-1]] = lam_x[self.ix[1:]], lam_x[self.iu[1:]]
        lx[self.islack[:-1]] = lam_x[self.islack[1:]]
        lg = lam_g.copy()
        for name, width in (("dynamics", NX), ("hitch", 1), ("accel", 1),
                            ("clearance", 4 * len(BODIES) * self.n_pieces)):
            if width == 0:
                continue
            rows = lam_g[self.constraint_groups[name]].copy()
            rows[:-width] = rows[width:]
            lg[self.constraint_groups[name]] = rows
        return lx, lg

    def violations(self, w: np.ndarray, p: np.ndarray) -> dict[str, float]:
        """Worst violation of each named constraint group at ``w``."""
        g = np.asarray(self.g_function(w, p)).ravel()
        viol = np.maximum(0.0, np.maximum(self.lbg - g, g - self.ubg))
        return {name: float(np.max(viol[rows], initial=0.0))
                for name, rows in self.constraint_groups.items()}


def _rectangle(body: BodyOutline, ref: tuple[ca.SX, ca.SX],
               heading: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """The four corners of ``body`` at its reference axle ``ref`` and ``heading``
    (the order of :func:`vehicle.geometry.tractor_corners`)."""
    half = body.width_m / 2
    c, sn = ca.cos(heading), ca.sin(heading)
    return [(ref[0] + c * lon - sn * lat, ref[1] + sn * lon + c * lat)
            for lon, lat in ((-body.rear_overhang_m, -half), (body.front_m, -half),
                             (body.front_m, half), (-body.rear_overhang_m, half))]


def as_lengths(values: Any) -> np.ndarray:
    """(L0, a, L1) as a float array of 3."""
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.size != 3 or not np.all(np.isfinite(arr)):
        raise ValueError(f"lengths must be 3 finite numbers (L0, a, L1), got {values!r}")
    return arr
