"""The NMPC: a multiple-shooting optimal control problem on the shared vehicle model.

Built once per tracker (``__init__``); every control step only sets parameters (measured
state, last speed, the reference window, the phase's weights) and bounds (the phase's speed
direction), and warm-starts from the previous solution shifted by one step.

Decision variables, stage-ordered: ``w = (x_0, u_0, x_1, u_1, ..., x_N)`` with states
``x = (x, y, θ0, θ1, δ)`` and inputs ``u = (v, δ̇)``. The cost is a weighted sum of squared
residuals (so a Gauss-Newton Hessian is exact up to the residuals' curvature)::

    Σ_{k=1}^{N-1} |e_k|²_{Q_p} + |e_N|²_{Q_t} + Σ_{k=0}^{N-1} |u_k − u_ref,k|²_{R_p}
        + |u_{N-1} − u_ref,N-1|²_{R_t}

where ``e`` stacks the tractor rear axle's longitudinal/lateral error in the reference
frame, its heading error, the same three for the trailer axle, the hitch error and the
steering error, and the input residual stacks speed error, steering rate and the speed change
per step (acceleration). Constraints, by name:

* ``initial``: x_0 = measured state;
* ``dynamics``: x_{k+1} = F(x_k, u_k) (RK4 of :mod:`vehicle.kinematics`);
* ``hitch``: |θ0 − θ1| <= ψ_max at k = 1..N;
* ``accel``: |v_k − v_{k−1}| <= a_max dt (v_{−1}: the speed applied last step);
* bounds: |δ| <= δ_max, |δ̇| <= δ̇_max, v within the phase's direction and speed limit.

Solvers: ``'ipopt'`` solves each step to convergence; ``'rti'`` is the real-time iteration —
one Gauss-Newton SQP step per control step, its QP solved by qrqp or osqp, with a few
iterations only where no warm start exists (first step, phase change); ``'rti-c'`` is the
same step with its Functions and its qrqp solves compiled from generated C
(:mod:`tracker.rti_c`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from tracker.reference import RefWindow
from tracker.settings import PHASES, TrackerSettings
from vehicle.kinematics import NU, NX, step_function
from vehicle.params import VehicleParams

N_STATE_ERR = 8
"""Residuals per stage: lon, lat, heading (tractor), lon, lat, heading (trailer), hitch, steer."""
N_INPUT_ERR = 3
"""Residuals per input: speed error, steering rate, acceleration."""

_IPOPT_DEFAULTS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "calc_lam_p": False,
    "ipopt.max_iter": 100,
    "ipopt.tol": 1e-6,
    "ipopt.acceptable_tol": 1e-4,
    # Warm-started from a nearby solution: start the barrier at about the final accuracy so
    # IPOPT does not first push the iterate into the interior. With mu_init this low the
    # monotone (Fiacco-McCormick) update needs as many iterations as the adaptive one (from
    # mu_init 1e-3 it needed twice as many) and each is cheaper: no quality-function
    # oracle and its extra back-solves (-8 % per step).
    "ipopt.mu_init": 1e-7,
    "ipopt.mu_strategy": "monotone",
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-6,
    "ipopt.warm_start_mult_bound_push": 1e-6,
    "ipopt.bound_push": 1e-6,
    "ipopt.linear_solver": "mumps",
    # MUMPS repeats its analysis on every call (IPOPT builds a new linear solver per solve);
    # the maximum-transversal permutation and scaling were half of it, ~0.35 ms a step. The
    # KKT systems here are well scaled (iterations and solutions unchanged without them).
    "ipopt.mumps_permuting_scaling": 0,
    "ipopt.mumps_scaling": 0,
}
_CASADI_NLPSOL_KEYS = frozenset({
    "print_time", "record_time", "expand", "calc_lam_p", "calc_lam_x", "calc_multipliers",
    "jit", "compiler", "jit_options", "jit_cleanup", "error_on_fail", "verbose",
    "bound_consistency", "warn_initial_bounds"})
"""solver_options keys passed to CasADi's nlpsol as they are; all others are IPOPT options."""
_OK_IPOPT = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
_CAPPED = "Maximum_Iterations_Exceeded"
_WARM_MAX_ITER = 10
"""Iteration cap of a warm IPOPT step: one that has not converged by then applies its
iterate when that keeps every limit (see ``_capped_ok``), since the step-time tail is these
long solves. Cold steps (phase starts) and iterates that break a limit go on, up to
``ipopt.max_iter`` in all; reaching that is a failed step, as before."""
CAPPED_APPLIED = "Capped_At_Feasible_Iterate"
"""Step status of a warm step stopped at the cap whose iterate was applied."""
_CAPPED_MAX_VIOLATION = 1e-6
"""Largest violation of the initial-state, hitch and acceleration constraints of a capped
warm iterate that is applied (the input and state bounds hold at every IPOPT iterate)."""
_CAPPED_MAX_DEFECT = 0.05
"""... and of its dynamics defects [m, rad]: they only shape the prediction, which the next
step re-solves from the measured state."""
_QP_FEAS_TOL = 1e-6
_QRQP_WARM_MAX_ITER = 50
"""qrqp iterations allowed from a warm active set before the cold solve takes over."""
"""Largest violation of its own (linearised) constraints an RTI QP step may have."""


def _qp_violation(sol: dict[str, Any], qp: dict[str, Any]) -> float:
    """Worst violation of the QP's bounds and linear constraints by its solution."""
    dw = np.asarray(sol["x"]).reshape(-1)
    adw = np.asarray(ca.mtimes(qp["a"], ca.DM(dw))).reshape(-1)
    parts = [qp["lbx"] - dw, dw - qp["ubx"], qp["lba"] - adw, adw - qp["uba"]]
    worst = float(np.max(np.concatenate([[0.0], *parts])))  # NaN propagates
    return worst if math.isfinite(worst) else math.inf


class _Buffered:
    """A CasADi Function evaluated in place on numpy arrays (no DM conversions).

    ``inputs`` / ``outputs`` map the Function's argument / result names onto preallocated
    flat arrays; write the inputs, :meth:`__call__`, read (copy) the outputs.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        # (casadi's stub asks for a size too; the binding takes it from the buffer view)
        self._buf: Any
        self._buf, self._eval = fun.buffer()
        self.inputs = {fun.name_in(i): np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())}
        self.outputs = {fun.name_out(i): np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())}
        for i, arr in enumerate(self.inputs.values()):
            self._buf.set_arg(i, arr.data)
        for i, arr in enumerate(self.outputs.values()):
            self._buf.set_res(i, arr.data)

    def share_input(self, name: str, arr: np.ndarray) -> None:
        """Read input ``name`` from ``arr`` (e.g. another buffer's output): no copy."""
        i = list(self.inputs).index(name)
        if arr.shape != self.inputs[name].shape:
            raise ValueError(f"{name}: {arr.shape} for {self.inputs[name].shape}")
        self.inputs[name] = arr
        self._buf.set_arg(i, arr.data)

    def __call__(self) -> None:
        self._eval()

    def ret(self) -> int:
        """The Function's return code of the last call (0: success)."""
        return int(self._buf.ret())

    def stats(self) -> dict[str, Any]:
        """The Function's statistics of the last call."""
        stats: dict[str, Any] = self._buf.stats()
        return stats


@dataclass(frozen=True)
class StepResult:
    """What one control step decided and how the solve went."""

    u: np.ndarray
    """Input to apply over the next step: (v [m/s], δ̇ [rad/s])."""
    success: bool
    """The solver converged (IPOPT: Solve_Succeeded or Solved_To_Acceptable_Level, or a warm
    step stopped at the iteration cap at a feasible iterate; RTI: the QP was solved)."""
    status: str
    """The solver's return status (or the reason the step failed)."""
    iterations: int
    """Solver iterations (IPOPT iterations; RTI: SQP iterations)."""
    solve_time_s: float
    """Wall time of the solve, parameter assembly included [s]."""
    fallback: bool
    """The solve failed and ``u`` comes from the previous plan, shifted."""
    consecutive_failures: int
    """Failed solves in a row up to and including this one."""
    states: np.ndarray
    """(N+1, 5) the plan's predicted states."""
    inputs: np.ndarray
    """(N, 2) the plan's inputs."""


class NmpcTracker:
    """NMPC path tracker for a tractor-semitrailer, built once.

    Parameters
    ----------
    params
        The controller's model of the vehicle (nominal lengths and limits).
    settings
        Horizon, step, solver, weights, limits.
    """

    def __init__(self, params: VehicleParams, settings: TrackerSettings | None = None) -> None:
        self.params = params
        self.settings = s = settings or TrackerSettings()
        self.N = N = s.horizon
        self.dt = dt = s.dt_s
        self.lengths = tuple(float(v) for v in params.lengths)
        self.max_hitch = math.radians(params.max_hitch_deg if s.max_hitch_deg is None
                                      else s.max_hitch_deg)
        self.accel = params.max_accel_mps2 if s.accel_mps2 is None else s.accel_mps2
        fwd, rev = s.speed_limits_mps(params)
        self.speed_limits = {"forward": (0.0, fwd), "straighten": (0.0, fwd),
                             "reverse": (-rev, 0.0)}
        self._F = step_function(params, dt, s.rk4_substeps)
        self._F_io = _Buffered(self._F)  # the warm start's tail, in place
        self.library: Path | None = None
        """'rti-c': the compiled library the step's Functions come from."""
        self.rti_functions: dict[str, ca.Function] = {}
        """'rti', 'rti-c': the step's Functions by role (interpreted), for C export."""
        self._c_step: Any = None  # 'rti-c': the compiled step (tracker.rti_c.CStep)
        self._build(self._F, N)
        # Square roots of each phase's weights, in the parameter layout (Qp, Rp, Qt, Rt).
        self._sqrt_weights = {}
        for ph in PHASES:
            wts = s.weights.for_phase(ph)
            self._sqrt_weights[ph] = np.concatenate(
                [np.sqrt(wts.Q_p.as_tuple()), np.sqrt(wts.R_p.as_tuple()),
                 np.sqrt(wts.Q_t.as_tuple()), np.sqrt(wts.R_t.as_tuple())])
        self._p = np.zeros(self._np)  # the parameter vector, rewritten in full every step
        # Each phase's bounds, built once (read only): (speed limits, lbx, ubx).
        self._phase_bounds: dict[str, tuple[tuple[float, float], np.ndarray, np.ndarray]] = {}
        if self._c_step is not None:
            self._c_step.pin(self._p)
        self._w: np.ndarray | None = None
        self._lam: tuple[np.ndarray, np.ndarray] | None = None  # IPOPT's (lam_x, lam_g)
        self._phase: str | None = None
        self._failures = 0
        self.n_solves = 0

    # ------------------------------------------------------------------ building
    def _build(self, F: ca.Function, N: int) -> None:
        nw = NX * (N + 1) + NU * N
        w = ca.SX.sym("w", nw)
        self._ix = np.array([[k * (NX + NU) + i for i in range(NX)] for k in range(N + 1)])
        self._iu = np.array([[k * (NX + NU) + NX + i for i in range(NU)] for k in range(N)])
        X = [w[self._ix[k].tolist()] for k in range(N + 1)]
        U = [w[self._iu[k].tolist()] for k in range(N)]

        # Parameters, one flat vector; slices remembered for packing.
        layout = [("x0", NX), ("v_prev", 1), ("tractor", 3 * (N + 1)), ("trailer", 3 * (N + 1)),
                  ("hitch", N + 1), ("steer", N + 1), ("speed", N), ("Qp", N_STATE_ERR),
                  ("Rp", N_INPUT_ERR), ("Qt", N_STATE_ERR), ("Rt", N_INPUT_ERR)]
        self._pslices: dict[str, slice] = {}
        start = 0
        for name, size in layout:
            self._pslices[name] = slice(start, start + size)
            start += size
        p = ca.SX.sym("p", start)

        def par(name: str) -> ca.SX:
            return p[self._pslices[name]]

        tractor = ca.reshape(par("tractor"), 3, N + 1)
        trailer = ca.reshape(par("trailer"), 3, N + 1)
        hitch_ref, steer_ref, speed_ref = par("hitch"), par("steer"), par("speed")
        # The weights enter as their square roots (packed numerically): sqrt at 0 has no
        # derivative, and the residual form is what Gauss-Newton needs.
        sqrt_q, sqrt_qt = par("Qp"), par("Qt")
        sqrt_r, sqrt_rt = par("Rp"), par("Rt")
        _, a, L1 = self.lengths

        def state_err(k: int) -> ca.SX:
            xk = X[k]
            th0, th1 = xk[2], xk[3]
            ax = xk[0] + a * ca.cos(th0) - L1 * ca.cos(th1)
            ay = xk[1] + a * ca.sin(th0) - L1 * ca.sin(th1)
            errs = []
            for (px, py, th), ref in (((xk[0], xk[1], th0), tractor[:, k]),
                                      ((ax, ay, th1), trailer[:, k])):
                c, sn = ca.cos(ref[2]), ca.sin(ref[2])
                dx, dy = px - ref[0], py - ref[1]
                errs += [c * dx + sn * dy, -sn * dx + c * dy, th - ref[2]]
            errs += [th0 - th1 - hitch_ref[k], xk[4] - steer_ref[k]]
            return ca.vertcat(*errs)

        def input_err(k: int) -> ca.SX:
            v_before = par("v_prev") if k == 0 else U[k - 1][0]
            return ca.vertcat(U[k][0] - speed_ref[k], U[k][1], (U[k][0] - v_before) / self.dt)

        res = [sqrt_q * state_err(k) for k in range(1, N)]
        res.append(sqrt_qt * state_err(N))
        res += [sqrt_r * input_err(k) for k in range(N)]
        res.append(sqrt_rt * input_err(N - 1))
        r = ca.vertcat(*res)

        g_groups: dict[str, list[ca.SX]] = {"initial": [X[0] - par("x0")], "dynamics": [],
                                            "hitch": [], "accel": []}
        for k in range(N):
            g_groups["dynamics"].append(X[k + 1] - F(X[k], U[k]))
            g_groups["hitch"].append(X[k + 1][2] - X[k + 1][3])
            v_before = par("v_prev") if k == 0 else U[k - 1][0]
            g_groups["accel"].append(U[k][0] - v_before)
        g_parts, lbg, ubg = [], [], []
        self.constraint_groups: dict[str, slice] = {}
        """Rows of each named constraint group in g."""
        row = 0
        dv = self.accel * self.dt
        for name, items in g_groups.items():
            expr = ca.vertcat(*items)
            n = expr.shape[0]
            self.constraint_groups[name] = slice(row, row + n)
            row += n
            g_parts.append(expr)
            bound = {"initial": 0.0, "dynamics": 0.0, "hitch": self.max_hitch, "accel": dv}[name]
            lbg.append(np.full(n, -bound))
            ubg.append(np.full(n, bound))
        g = ca.vertcat(*g_parts)
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)

        lbx, ubx = np.full(nw, -np.inf), np.full(nw, np.inf)
        dmax, rate = self.params.max_steer_rad, self.params.max_steer_rate_radps
        lbx[self._ix[1:, 4]], ubx[self._ix[1:, 4]] = -dmax, dmax
        lbx[self._iu[:, 1]], ubx[self._iu[:, 1]] = -rate, rate
        self._lbx, self._ubx = lbx, ubx
        self._nw, self._np = nw, start
        self._cost = ca.Function("cost", [w, p], [ca.sumsqr(r)])
        self._g_fun = ca.Function("g", [w, p], [g])

        opts = dict(self.settings.solver_options)
        if self.settings.solver == "ipopt":
            merged = dict(_IPOPT_DEFAULTS)
            for key, value in opts.items():
                # Plain IPOPT option names are accepted and prefixed.
                known = key.startswith("ipopt.") or key in _CASADI_NLPSOL_KEYS
                merged[key if known else f"ipopt.{key}"] = value
            # the configured limit counts over all rounds; each round stops at the warm cap
            self._max_iter = int(merged["ipopt.max_iter"])
            merged["ipopt.max_iter"] = min(_WARM_MAX_ITER, self._max_iter)
            self._solver = ca.nlpsol("nmpc", "ipopt", {"x": w, "p": p, "f": ca.sumsqr(r), "g": g},
                                     merged)
            # Called through a FunctionBuffer on preallocated arrays: converting numpy
            # arguments to DM and back costs ~0.3 ms per step (about 10 % of a solve).
            self._ipopt_io = _Buffered(self._solver)
            self._ipopt_io.inputs["lbg"][:] = self._lbg
            self._ipopt_io.inputs["ubg"][:] = self._ubg
        else:
            J = ca.jacobian(r, w)
            H = ca.mtimes(J.T, J) + 1e-8 * ca.SX.eye(nw)  # Gauss-Newton, regularised
            grad = ca.mtimes(J.T, r)
            A = ca.jacobian(g, w)
            self._qp_data = ca.Function("qp_data", [w, p],
                                        [H, ca.densify(grad), A, ca.densify(g)])
            qp_opts = self._qp_options(self.settings.qp_solver, opts)
            sparsity = {"h": H.sparsity(), "a": A.sparsity()}
            self._qp = ca.conic("rti_qp", self.settings.qp_solver, sparsity, qp_opts)
            # Warm-started from the last active set qrqp needs a few iterations; when that
            # start is bad (noisy steps) it can cycle to its 1000-iteration limit (~100 ms):
            # cap the warm attempt and fall back to the cold solve.
            warm_opts = dict(qp_opts)
            if self.settings.qp_solver == "qrqp":
                warm_opts.setdefault("max_iter", _QRQP_WARM_MAX_ITER)
            self._qp_warm = ca.conic("rti_qp_warm", self.settings.qp_solver, sparsity, warm_opts)
            # qrqp (active set) can stall on degenerate active sets; such a QP is retried
            # with OSQP (ADMM, slower but robust) rather than failing the step.
            self._qp_retry = (ca.conic("rti_qp_retry", "osqp", sparsity,
                                       self._qp_options("osqp", {}))
                              if self.settings.qp_solver != "osqp" else None)
            a_sym, dw_sym = ca.SX.sym("a", A.sparsity()), ca.SX.sym("dw", nw)
            funs = {"qp_data": self._qp_data, "qp": self._qp, "qp_warm": self._qp_warm,
                    "a_dw": ca.Function("a_dw", [a_sym, dw_sym], [ca.mtimes(a_sym, dw_sym)]),
                    "F": self._F}
            self.rti_functions = dict(funs)
            if self.settings.solver == "rti-c":
                from tracker.rti_c import compiled

                funs, self.library, self._c_step = compiled(self)
                self._F_io = _Buffered(funs["F"])
            # Evaluated in place: the QP reads H, ∇f and A straight from qp_data's output
            # arrays, and A·Δw for the feasibility check comes from the same arrays (the DM
            # conversions were half of an RTI step).
            self._qpd_io = _Buffered(funs["qp_data"])
            self._qp_io = _Buffered(funs["qp_warm"])
            for name, i in (("h", 0), ("g", 1), ("a", 2)):
                if self._qp.sparsity_in(name) != self._qp_data.sparsity_out(i):
                    raise RuntimeError(f"QP input {name!r} sparsity differs from qp_data's")
                self._qp_io.share_input(name, self._qpd_io.outputs[self._qp_data.name_out(i)])
            self._qp_cold_io = _Buffered(funs["qp"])  # the same inputs, its own outputs
            for name, arr in self._qp_io.inputs.items():
                self._qp_cold_io.share_input(name, arr)
            self._adw_io = _Buffered(funs["a_dw"])
            self._adw_io.share_input("i0", self._qpd_io.outputs[self._qp_data.name_out(2)])

    @staticmethod
    def _qp_options(name: str, user: dict[str, Any]) -> dict[str, Any]:
        base: dict[str, Any]
        if name == "qrqp":
            base = {"print_iter": False, "print_header": False, "print_info": False,
                    "error_on_fail": False}
        else:
            base = {"osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7,
                             "max_iter": 10000, "polish": True},
                    "warm_start_primal": True, "error_on_fail": False}
        base.update(user)
        return base

    # ------------------------------------------------------------------ stepping
    def reset(self) -> None:
        """Forget the warm start and the failure count."""
        self._w, self._lam, self._phase, self._failures = None, None, None, 0

    @property
    def consecutive_failures(self) -> int:
        """Failed solves in a row so far."""
        return self._failures

    def _pack(self, x0: np.ndarray, v_prev: float, ref: RefWindow, phase: str) -> np.ndarray:
        """The step's parameter vector, in a buffer reused by every step (valid until the
        next call)."""
        sl, n1, p = self._pslices, self.N + 1, self._p
        p[sl["x0"]] = x0
        p[sl["v_prev"]] = v_prev
        for name, arr, i in (("tractor", ref.tractor, 2), ("trailer", ref.trailer, 3)):
            block = p[sl[name]].reshape(n1, 3)  # a view: stage-major (x, y, heading)
            block[:] = arr
            # Unwrap the reference headings onto the measured ones (errors are plain
            # differences).
            # (Python's round, like numpy's, rounds halves to even.)
            block[:, 2] += 2 * math.pi * round((float(x0[i]) - float(block[0, 2]))
                                               / (2 * math.pi))
        p[sl["hitch"]], p[sl["steer"]], p[sl["speed"]] = ref.hitch, ref.steer, ref.speed
        p[sl["Qp"].start:sl["Rt"].stop] = self._sqrt_weights[phase]
        return p

    def _bounds(self, phase: str) -> tuple[np.ndarray, np.ndarray]:
        """The phase's bounds of w (read only, built once per phase and speed limits)."""
        limits = self.speed_limits[phase]
        cached = self._phase_bounds.get(phase)
        if cached is not None and cached[0] == limits:
            return cached[1], cached[2]
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[self._iu[:, 0]], ubx[self._iu[:, 0]] = limits
        for arr in (lbx, ubx):
            arr.flags.writeable = False
            if self._c_step is not None:
                self._c_step.pin(arr)
        self._phase_bounds[phase] = (limits, lbx, ubx)
        return lbx, ubx

    def _step_model(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """One step of the prediction model, in place (no DM conversions)."""
        xin, uin = self._F_io.inputs.values()
        xin[:], uin[:] = x, u
        self._F_io()
        return next(iter(self._F_io.outputs.values())).copy()

    def _initial_guess(self, x0: np.ndarray, ref: RefWindow) -> np.ndarray:
        """Roll the model forward at the reference speeds, wheels held."""
        w = np.zeros(self._nw)
        xk = x0.copy()
        for k in range(self.N):
            uk = np.array([ref.speed[k], 0.0])
            w[self._ix[k]], w[self._iu[k]] = xk, uk
            xk = self._step_model(xk, uk)
        w[self._ix[self.N]] = xk
        return w

    def _shifted(self, w: np.ndarray, steps: int = 1) -> np.ndarray:
        """The plan moved ``steps`` steps ahead, its tail extended by holding the last input."""
        # Stage-ordered w = (x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N): one shift moves every
        # block one stage ahead, keeps u_{N-1} and appends F(x_N, u_{N-1}).
        size, last = NX + NU, self.N * (NX + NU)
        out = w.copy()
        for _ in range(steps):
            src = out.copy()
            out[:last - size] = src[size:last]
            out[last - size:last - NU] = src[last:]
            out[last:] = self._step_model(src[last:], src[last - NU:last])
        return out

    def _shift_multipliers(self, lam_x: np.ndarray,
                           lam_g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Multipliers moved one stage ahead, like the primal plan (last stage repeated)."""
        lx = lam_x.copy()
        lx[self._ix[:-1]], lx[self._iu[:-1]] = lam_x[self._ix[1:]], lam_x[self._iu[1:]]
        lg = lam_g.copy()
        for name, width in (("dynamics", NX), ("hitch", 1), ("accel", 1)):
            rows = lam_g[self.constraint_groups[name]].copy()
            rows[:-width] = rows[width:]
            lg[self.constraint_groups[name]] = rows
        return lx, lg

    def step(self, x_meas: Any, ref: RefWindow, phase: str, v_prev: float) -> StepResult:
        """One control step.

        Parameters
        ----------
        x_meas
            The measured state (5,).
        ref
            The reference over the horizon (``horizon + 1`` stages).
        phase
            'forward', 'straighten' or 'reverse' (weights and speed direction).
        v_prev
            The speed applied over the previous step (for the acceleration bound).

        Returns
        -------
        StepResult
            The input to apply; on a failed solve, the previous plan's next input (fallback).
        """
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {', '.join(map(repr, PHASES))}; got {phase!r}")
        if ref.speed.shape[0] != self.N:
            raise ValueError(f"reference window has {ref.speed.shape[0]} steps, the NMPC "
                             f"horizon is {self.N}")
        x0 = np.asarray(x_meas, dtype=float).reshape(-1).copy()
        dmax = self.params.max_steer_rad
        x0[4] = min(max(x0[4], -dmax), dmax)  # a noisy steering reading beyond the stop
        p = self._pack(x0, v_prev, ref, phase)
        lbx, ubx = self._bounds(phase)
        cold = self._w is None or phase != self._phase
        if self._c_step is not None:  # 'rti-c': warm start and iterations in one C call
            t0 = time.perf_counter()
            try:
                w, success, status, iters = self._solve_c(p, lbx, ubx, cold)
            except Exception as exc:  # a solver crash is a failed step, never a crashed loop
                w, success, status, iters = self._c_step.guess_out, False, f"exception: {exc}", 0
            guess = self._c_step.guess_out
        else:
            guess = self._initial_guess(x0, ref) if cold else self._shifted(self._w)  # type: ignore[arg-type]
            guess[self._ix[0]] = x0
            # Keep the guess inside the bounds (the phase's speed sign may have changed).
            guess = np.clip(guess, lbx, ubx)
            t0 = time.perf_counter()
            try:
                w, success, status, iters = self._solve(guess, p, lbx, ubx, cold)
            except Exception as exc:  # a solver crash is a failed step, never a crashed loop
                w, success, status, iters = guess, False, f"exception: {exc}", 0
        elapsed = time.perf_counter() - t0
        self.n_solves += 1
        if success and np.isfinite(w).all():
            self._failures = 0
            self._w, self._phase = w, phase
            u = w[self._iu[0]].copy()
            fallback = False
        else:
            success = False
            self._failures += 1
            # Apply the previous plan, shifted by one more step per failure in a row; keep it
            # as the warm start. A plan holding NaN/inf is no plan: drop it (and the
            # multipliers), so the next step starts cold instead of failing on it forever.
            # Without a plan, brake at the acceleration limit with the wheels held.
            if self._w is not None and not np.all(np.isfinite(self._w)):
                self._w, self._lam, self._phase = None, None, None
            if self._w is not None and phase == self._phase:
                self._w = self._shifted(self._w)
                w = self._w
                u = w[self._iu[0]].copy()
            else:
                w = guess.copy()  # (rti-c: the guess buffer is reused)
                v = float(v_prev) if math.isfinite(v_prev) else 0.0
                u = np.array([math.copysign(max(0.0, abs(v) - self.accel * self.dt), v), 0.0])
            fallback = True
        # The QP keeps the bounds to its tolerance; the truck keeps them exactly.
        u = np.clip(u, lbx[self._iu[0]], ubx[self._iu[0]])
        return StepResult(u=u, success=success, status=status, iterations=iters,
                          solve_time_s=elapsed, fallback=fallback,
                          consecutive_failures=self._failures,
                          states=w[self._ix], inputs=w[self._iu])  # (indexing copies)

    def _solve_c(self, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                 cold: bool) -> tuple[np.ndarray, bool, str, int]:
        """'rti-c': the warm start and the RTI iterations in C; a step that fails there is
        redone by the Python chain (:meth:`_rti`) from the same warm start."""
        from tracker.rti_c import solved_status

        iterations = self.settings.rti_warmup_iterations if cold else 1
        lam = None if cold else self._lam
        flag, w, it, codes = self._c_step.iterate(None if cold else self._w, p, lbx, ubx, lam,
                                                  iterations)
        if flag == 0 and (status := solved_status(codes)) is not None:
            self._lam = (self._c_step.lam_x.copy(), self._c_step.lam_a.copy())
            return w, True, status, it
        # Failed in C: the chain repeats it and adds the OSQP retry.
        return self._rti(self._c_step.guess_out.copy(), p, lbx, ubx, iterations, lam)

    def _solve(self, guess: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
               cold: bool) -> tuple[np.ndarray, bool, str, int]:
        if self.settings.solver == "ipopt":
            io = self._ipopt_io
            args = io.inputs
            args["x0"][:], args["p"][:], args["lbx"][:], args["ubx"][:] = guess, p, lbx, ubx
            if not cold and self._lam is not None:
                # Primal and dual warm start: from a shifted solution IPOPT then needs one or
                # two iterations, against five from the primal point alone.
                args["lam_x0"][:], args["lam_g0"][:] = self._shift_multipliers(*self._lam)
            else:
                args["lam_x0"][:], args["lam_g0"][:] = 0.0, 0.0
            status, iters = self._ipopt_rounds(p, cold)
            sol = io.outputs
            ok = status in _OK_IPOPT or status == CAPPED_APPLIED
            if ok:
                self._lam = (sol["lam_x"].copy(), sol["lam_g"].copy())
            return sol["x"].copy(), ok, status, iters
        if cold:
            return self._rti(guess, p, lbx, ubx, self.settings.rti_warmup_iterations, None)
        return self._rti(guess, p, lbx, ubx, 1, self._lam)

    def _ipopt_rounds(self, p: np.ndarray, cold: bool) -> tuple[str, int]:
        """Run IPOPT on the loaded inputs in rounds of ``_WARM_MAX_ITER`` iterations: at the
        cap a warm step whose iterate keeps every limit stops (``CAPPED_APPLIED``); a cold
        one, or one that breaks a limit, continues from its iterate (primal and dual) until
        ``ipopt.max_iter`` iterations in all."""
        io = self._ipopt_io
        iters = 0
        while True:
            io()
            stats = io.stats()
            status = str(stats.get("return_status", "unknown"))
            iters += int(stats.get("iter_count", 0))
            out = io.outputs
            if status != _CAPPED or iters >= self._max_iter:
                return status, iters
            if not cold and self._capped_ok(out["x"], p):
                return CAPPED_APPLIED, iters
            io.inputs["x0"][:] = out["x"]
            io.inputs["lam_x0"][:], io.inputs["lam_g0"][:] = out["lam_x"], out["lam_g"]

    def _capped_ok(self, w: np.ndarray, p: np.ndarray) -> bool:
        """Whether an iterate stopped at the iteration cap keeps every limit (then its first
        input is applied like a converged one)."""
        g = np.asarray(self._g_fun(w, p)).ravel()
        viol = np.maximum(0.0, np.maximum(self._lbg - g, g - self._ubg))
        for name, rows in self.constraint_groups.items():
            limit = _CAPPED_MAX_DEFECT if name == "dynamics" else _CAPPED_MAX_VIOLATION
            if not np.max(viol[rows], initial=0.0) <= limit:
                return False
        return True

    def _rti(self, w: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
             iterations: int,
             lam: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, bool, str, int]:
        status = "not run"
        name = self.settings.qp_solver
        qd, qp_io = self._qpd_io, self._qp_io
        qin = qp_io.inputs
        h_out, grad_out, a_out, g_out = (qd.outputs[k] for k in qd.outputs)
        # The active set of the last QP, shifted like the plan, starts qrqp's: where the
        # acceleration bound is active along the horizon a cold active set cost ~30
        # iterations (5 ms); the QP is strictly convex, so the solution does not change.
        if lam is not None:
            qin["lam_x0"][:], qin["lam_a0"][:] = self._shift_multipliers(*lam)
        else:
            qin["lam_x0"][:], qin["lam_a0"][:] = 0.0, 0.0
        self._lam = None
        for it in range(1, iterations + 1):
            qd.inputs["i0"][:], qd.inputs["i1"][:] = w, p
            qd()
            np.subtract(self._lbg, g_out, out=qin["lba"])
            np.subtract(self._ubg, g_out, out=qin["uba"])
            np.subtract(lbx, w, out=qin["lbx"])
            np.subtract(ubx, w, out=qin["ubx"])
            warm = bool(qin["lam_x0"].any() or qin["lam_a0"].any())
            io = qp_io if warm else self._qp_cold_io
            ok, status = self._qp_attempt(io, f"{name}: ")
            if not ok and warm:
                # A warm active set from a noisy step can leave qrqp without a search
                # direction: solve it cold (as without warm start) before the OSQP retry.
                qin["lam_x0"][:], qin["lam_a0"][:] = 0.0, 0.0
                io = self._qp_cold_io
                ok, cold_status = self._qp_attempt(io, f"{name} cold: ")
                status += "; " + cold_status
            sol: dict[str, Any] = io.outputs
            if not ok and self._qp_retry is not None:
                qp_args: dict[str, Any] = {
                    "h": ca.DM(self._qp_data.sparsity_out(0), h_out), "g": grad_out.copy(),
                    "a": ca.DM(self._qp_data.sparsity_out(2), a_out),
                    "lba": qin["lba"].copy(), "uba": qin["uba"].copy(),
                    "lbx": qin["lbx"].copy(), "ubx": qin["ubx"].copy()}
                sol = self._qp_retry(**qp_args)
                retry = self._qp_retry.stats()
                status += f"; osqp: {retry.get('return_status', 'unknown')}"
                ok = bool(retry.get("success", False))
                if ok and (gap := _qp_violation(sol, qp_args)) > _QP_FEAS_TOL:
                    ok = False
                    status += f" (constraints violated by {gap:.3g})"
            if not ok:
                return w, False, status, it
            qin["lam_x0"][:] = np.asarray(sol["lam_x"]).reshape(-1)
            qin["lam_a0"][:] = np.asarray(sol["lam_a"]).reshape(-1)
            self._lam = (qin["lam_x0"].copy(), qin["lam_a0"].copy())
            dw = np.asarray(sol["x"]).reshape(-1)
            w = w + dw
            if np.max(np.abs(dw)) < 1e-6:
                return w, True, status, it
        return w, True, status, iterations

    def _qp_attempt(self, qp_io: _Buffered, label: str) -> tuple[bool, str]:
        """Solve the RTI QP held in the buffers; success and status."""
        qin = qp_io.inputs
        qp_io()
        if self.settings.solver == "rti-c":
            from tracker.rti_c import qp_outcome

            ok, message = qp_outcome(qp_io.ret())
        else:
            stats = qp_io.stats()
            ok, message = bool(stats.get("success", False)), stats.get("return_status", "unknown")
        status = f"{label}{message}"
        if ok:
            # qrqp can report success on a step that breaks the QP's own constraints
            # (seen: |v_0 - v_prev| three times the acceleration bound): check them.
            dw = qp_io.outputs["x"]
            self._adw_io.inputs["i1"][:] = dw
            self._adw_io()
            adw = self._adw_io.outputs["o0"]
            gap = float(np.max(np.concatenate(
                [[0.0], qin["lbx"] - dw, dw - qin["ubx"], qin["lba"] - adw,
                 adw - qin["uba"]])))  # NaN propagates
            if not math.isfinite(gap):
                gap = math.inf
            if gap > _QP_FEAS_TOL:
                ok = False
                status += f" (constraints violated by {gap:.3g})"
        return ok, status

    def cost(self, w: np.ndarray, p: np.ndarray) -> float:
        """The NMPC objective at ``w`` (diagnostics)."""
        return float(self._cost(w, p))
