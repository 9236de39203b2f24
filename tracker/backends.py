"""Solver backends of the NMPC: one :class:`Backend` protocol, three implementations.

A backend solves the :class:`~tracker.formulation.Formulation` of one control step from the
previous accepted plan (or cold) and says how it went (:class:`BackendResult`). It keeps only
what a warm start needs between steps (multipliers, active sets). The tracker
(:class:`~tracker.nmpc.NmpcTracker`) owns the plan and the fallback; replacing
``tracker.backend`` is the seam for fault injection.

* ``ipopt`` (:class:`IpoptBackend`): each step solved to convergence, warm-started in primal
  and dual; a warm step stopped at the iteration cap applies its iterate only when that keeps
  every limit.
* ``rti`` (:class:`RtiBackend`): the real-time iteration — one Gauss-Newton SQP step per
  control step, its QP solved by qrqp or osqp, with a few iterations only where no warm start
  exists (first step, phase change).
* ``rti-c`` (:class:`RtiCBackend`): the same step with its Functions and qrqp solves compiled
  from generated C (:mod:`tracker.rti_c`); a step that fails there is redone by the ``rti``
  chain on the compiled Functions.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Protocol

import casadi as ca
import numpy as np

from tracker.buffered import Buffered
from tracker.formulation import Formulation
from tracker.results import BackendResult
from tracker.settings import TrackerSettings

IPOPT_DEFAULTS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "calc_lam_p": False,
    "ipopt.max_iter": 100,
    "ipopt.tol": 1e-6,
    "ipopt.acceptable_tol": 1e-4,
    # Warm-started from a nearby solution: start the barrier at about the final accuracy so
    # IPOPT does not first push the iterate into the interior. With mu_init this low the
    # monotone (Fiacco-McCormick) update needs no more iterations than the adaptive one, and
    # each is cheaper (no quality-function oracle and its extra back-solves).
    "ipopt.mu_init": 1e-7,
    "ipopt.mu_strategy": "monotone",
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-6,
    "ipopt.warm_start_mult_bound_push": 1e-6,
    "ipopt.bound_push": 1e-6,
    "ipopt.linear_solver": "mumps",
    # MUMPS repeats its analysis on every call (IPOPT builds a new linear solver per solve);
    # the maximum-transversal permutation and scaling are most of it, and the KKT systems
    # here are well scaled without them.
    "ipopt.mumps_permuting_scaling": 0,
    "ipopt.mumps_scaling": 0,
}
"""IPOPT options of the ``ipopt`` backend; ``TrackerSettings.solver_options`` override them."""
CASADI_NLPSOL_KEYS = frozenset({
    "print_time", "record_time", "expand", "calc_lam_p", "calc_lam_x", "calc_multipliers",
    "jit", "compiler", "jit_options", "jit_cleanup", "error_on_fail", "verbose",
    "bound_consistency", "warn_initial_bounds"})
"""solver_options keys passed to CasADi's nlpsol as they are; all others are IPOPT options."""
OK_IPOPT = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT statuses of a converged step."""
_CAPPED = "Maximum_Iterations_Exceeded"
WARM_MAX_ITER = 7
"""Default iteration cap of a warm IPOPT step: one that has not converged by then applies its
iterate when that keeps every limit (:meth:`IpoptBackend.capped_ok`), since the step-time
tail is these long solves (under measurement noise a warm step needs several iterations
where bounds switch between active and inactive; a nominal warm step rarely more than
three). Cold steps (phase starts) and iterates that break a limit go on, up to
``ipopt.max_iter`` in all; reaching that is a failed step."""
CAPPED_APPLIED = "Capped_At_Feasible_Iterate"
"""Step status of a warm step stopped at the cap whose iterate was applied."""
CAPPED_MAX_VIOLATION = 1e-6
"""Largest violation of the initial-state, hitch and acceleration constraints of a capped
warm iterate that is applied (the input and state bounds hold at every IPOPT iterate)."""
CAPPED_MAX_DEFECT = 0.05
"""... and of its dynamics defects [m, rad]: they only shape the prediction, which the next
step re-solves from the measured state."""
QP_FEAS_TOL = 1e-6
"""Largest violation of its own (linearised) constraints an RTI QP step may have."""
QRQP_WARM_MAX_ITER = 50
"""qrqp iterations allowed from a warm active set before the cold solve takes over."""


class Backend(Protocol):
    """What :class:`~tracker.nmpc.NmpcTracker` needs from a solver backend."""

    def solve(self, w_prev: np.ndarray | None, p: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray) -> BackendResult:
        """Solve the step with parameters ``p`` and bounds ``lbx``/``ubx`` from the previous
        accepted plan ``w_prev`` (None: cold, at the first step and at phase changes)."""
        ...

    def reset(self) -> None:
        """Forget the warm start (multipliers, active sets)."""
        ...


def _qp_violation(sol: dict[str, Any], qp: dict[str, Any]) -> float:
    """Worst violation of the QP's bounds and linear constraints by its solution."""
    dw = np.asarray(sol["x"]).reshape(-1)
    adw = np.asarray(ca.mtimes(qp["a"], ca.DM(dw))).reshape(-1)
    parts = [qp["lbx"] - dw, dw - qp["ubx"], qp["lba"] - adw, adw - qp["uba"]]
    worst = float(np.max(np.concatenate([[0.0], *parts])))  # NaN propagates
    return worst if math.isfinite(worst) else math.inf


def ipopt_options(user: Any) -> dict[str, Any]:
    """:data:`IPOPT_DEFAULTS` with ``user``'s options; plain IPOPT names are prefixed."""
    merged = dict(IPOPT_DEFAULTS)
    for key, value in dict(user).items():
        known = key.startswith("ipopt.") or key in CASADI_NLPSOL_KEYS
        merged[key if known else f"ipopt.{key}"] = value
    return merged


class _WarmStarted:
    """A backend whose warm start between steps is the last solve's multipliers."""

    lam: tuple[np.ndarray, np.ndarray] | None = None
    """The last solve's multipliers (bounds, constraints); None: start cold."""

    def reset(self) -> None:
        """Forget the multipliers (the next solve starts without an active set)."""
        self.lam = None


class IpoptBackend(_WarmStarted):
    """Each step solved by IPOPT, warm-started from the shifted plan and multipliers.

    Parameters
    ----------
    formulation
        The problem.
    solver_options
        IPOPT / nlpsol options over :data:`IPOPT_DEFAULTS`.
    warm_max_iter
        Iteration cap of a warm step (:data:`WARM_MAX_ITER`).
    """

    def __init__(self, formulation: Formulation, solver_options: Any = None,
                 warm_max_iter: int = WARM_MAX_ITER) -> None:
        self.formulation = f = formulation
        merged = ipopt_options(solver_options or {})
        # the configured limit counts over all rounds; each round stops at the warm cap
        self.max_iter = int(merged["ipopt.max_iter"])
        merged["ipopt.max_iter"] = min(warm_max_iter, self.max_iter)
        self.solver = ca.nlpsol("nmpc", "ipopt", f.nlp(), merged)
        # Called through a FunctionBuffer on preallocated arrays: converting numpy arguments
        # to DM and back is a noticeable part of a warm solve.
        self._io = Buffered(self.solver)
        self._io.inputs["lbg"][:] = f.lbg
        self._io.inputs["ubg"][:] = f.ubg
        self.lam = None

    def solve(self, w_prev: np.ndarray | None, p: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray) -> BackendResult:
        """One step (:meth:`Backend.solve`)."""
        guess = self.formulation.warm_start(w_prev, p, lbx, ubx)
        cold = w_prev is None
        args = self._io.inputs
        args["x0"][:], args["p"][:], args["lbx"][:], args["ubx"][:] = guess, p, lbx, ubx
        if not cold and self.lam is not None:
            # Primal and dual warm start: from a shifted solution IPOPT then needs one or two
            # iterations, several more from the primal point alone.
            args["lam_x0"][:], args["lam_g0"][:] = self.formulation.shift_multipliers(*self.lam)
        else:
            args["lam_x0"][:], args["lam_g0"][:] = 0.0, 0.0
        status, iters = self._rounds(p, cold)
        sol = self._io.outputs
        ok = status in OK_IPOPT or status == CAPPED_APPLIED
        if ok:
            self.lam = (sol["lam_x"].copy(), sol["lam_g"].copy())
        return BackendResult(sol["x"].copy(), ok, status, iters, guess)

    def _rounds(self, p: np.ndarray, cold: bool) -> tuple[str, int]:
        """Run IPOPT on the loaded inputs in rounds of the warm cap: at the cap a warm step
        whose iterate keeps every limit stops (``CAPPED_APPLIED``); a cold one, or one that
        breaks a limit, continues from its iterate (primal and dual) until
        ``ipopt.max_iter`` iterations in all."""
        io = self._io
        iters = 0
        while True:
            io()
            stats = io.stats()
            status = str(stats.get("return_status", "unknown"))
            iters += int(stats.get("iter_count", 0))
            out = io.outputs
            if status != _CAPPED or iters >= self.max_iter:
                return status, iters
            if not cold and self.capped_ok(out["x"], p):
                return CAPPED_APPLIED, iters
            io.inputs["x0"][:] = out["x"]
            io.inputs["lam_x0"][:], io.inputs["lam_g0"][:] = out["lam_x"], out["lam_g"]

    def capped_ok(self, w: np.ndarray, p: np.ndarray) -> bool:
        """Whether an iterate stopped at the iteration cap keeps every limit (then its first
        input is applied like a converged one)."""
        for name, worst in self.formulation.violations(w, p).items():
            limit = CAPPED_MAX_DEFECT if name == "dynamics" else CAPPED_MAX_VIOLATION
            if not worst <= limit:  # NaN fails
                return False
        return True


def _qp_options(name: str, user: Any) -> dict[str, Any]:
    base: dict[str, Any]
    if name == "qrqp":
        base = {"print_iter": False, "print_header": False, "print_info": False,
                "error_on_fail": False}
    else:
        base = {"osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7,
                         "max_iter": 10000, "polish": True},
                "warm_start_primal": True, "error_on_fail": False}
    base.update(dict(user))
    return base


def rti_functions(formulation: Formulation, settings: TrackerSettings) -> dict[str, ca.Function]:
    """The RTI step's Functions by role (:data:`tracker.rti_c.ROLES`), interpreted: QP data
    at the linearisation point, the cold and the warm-started QP, A·Δw, the model."""
    f = formulation
    r, g, w = f.residuals, f.g, f.w
    J = ca.jacobian(r, w)
    H = ca.mtimes(J.T, J) + 1e-8 * ca.SX.eye(f.nw)  # Gauss-Newton, regularised
    grad = ca.mtimes(J.T, r)
    A = ca.jacobian(g, w)
    qp_data = ca.Function("qp_data", [w, f.p], [H, ca.densify(grad), A, ca.densify(g)])
    qp_opts = _qp_options(settings.qp_solver, settings.solver_options)
    sparsity = {"h": H.sparsity(), "a": A.sparsity()}
    qp = ca.conic("rti_qp", settings.qp_solver, sparsity, qp_opts)
    # Warm-started from the last active set qrqp needs a few iterations; when that start is
    # bad (noisy steps) it can cycle to its iteration limit: cap the warm attempt and fall
    # back to the cold solve.
    warm_opts = dict(qp_opts)
    if settings.qp_solver == "qrqp":
        warm_opts.setdefault("max_iter", QRQP_WARM_MAX_ITER)
    qp_warm = ca.conic("rti_qp_warm", settings.qp_solver, sparsity, warm_opts)
    a_sym, dw_sym = ca.SX.sym("a", A.sparsity()), ca.SX.sym("dw", f.nw)
    return {"qp_data": qp_data, "qp": qp, "qp_warm": qp_warm,
            "a_dw": ca.Function("a_dw", [a_sym, dw_sym], [ca.mtimes(a_sym, dw_sym)]),
            "F": f.F}


class RtiBackend(_WarmStarted):
    """The real-time iteration: Gauss-Newton SQP steps, QPs in place on shared buffers.

    Parameters
    ----------
    formulation
        The problem.
    settings
        ``qp_solver``, ``solver_options`` (of the QP solver) and ``rti_warmup_iterations``.
    functions
        The interpreted Functions by role (default :func:`rti_functions`).
    compiled
        Compiled counterparts to evaluate instead (``rti-c``: return codes, not stats).
    """

    def __init__(self, formulation: Formulation, settings: TrackerSettings,
                 functions: dict[str, ca.Function] | None = None,
                 compiled: dict[str, ca.Function] | None = None) -> None:
        self.formulation = formulation
        self.warmup_iterations = settings.rti_warmup_iterations
        self.qp_solver = settings.qp_solver
        self.functions = functions if functions is not None else rti_functions(formulation,
                                                                               settings)
        """The step's Functions by role (interpreted), for C export."""
        self._compiled = compiled is not None
        funs = compiled if compiled is not None else self.functions
        self._qp_data = self.functions["qp_data"]
        qp = self.functions["qp"]
        # qrqp (active set) can stall on degenerate active sets; such a QP is retried with
        # OSQP (ADMM, slower but robust) rather than failing the step.
        self._qp_retry = (ca.conic("rti_qp_retry", "osqp",
                                   {"h": self._qp_data.sparsity_out(0),
                                    "a": self._qp_data.sparsity_out(2)},
                                   _qp_options("osqp", {}))
                          if settings.qp_solver != "osqp" else None)
        # Evaluated in place: the QP reads H, ∇f and A straight from qp_data's output
        # arrays, and A·Δw for the feasibility check comes from the same arrays.
        self._qpd_io = Buffered(funs["qp_data"])
        self._qp_io = Buffered(funs["qp_warm"])
        for name, i in (("h", 0), ("g", 1), ("a", 2)):
            if qp.sparsity_in(name) != self._qp_data.sparsity_out(i):
                raise RuntimeError(f"QP input {name!r} sparsity differs from qp_data's")
            self._qp_io.share_input(name, self._qpd_io.outputs[self._qp_data.name_out(i)])
        self._qp_cold_io = Buffered(funs["qp"])  # the same inputs, its own outputs
        for name, arr in self._qp_io.inputs.items():
            self._qp_cold_io.share_input(name, arr)
        self._adw_io = Buffered(funs["a_dw"])
        self._adw_io.share_input("i0", self._qpd_io.outputs[self._qp_data.name_out(2)])
        self.lam = None

    def solve(self, w_prev: np.ndarray | None, p: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray) -> BackendResult:
        """One step (:meth:`Backend.solve`)."""
        guess = self.formulation.warm_start(w_prev, p, lbx, ubx)
        if w_prev is None:
            return self.iterate(guess, p, lbx, ubx, self.warmup_iterations, None)
        return self.iterate(guess, p, lbx, ubx, 1, self.lam)

    def iterate(self, w: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                iterations: int, lam: tuple[np.ndarray, np.ndarray] | None) -> BackendResult:
        """Up to ``iterations`` SQP iterations from ``w`` (the active set ``lam`` shifted)."""
        guess, status = w, "not run"
        f = self.formulation
        qd, qin = self._qpd_io, self._qp_io.inputs
        h_out, grad_out, a_out, g_out = (qd.outputs[k] for k in qd.outputs)
        # The active set of the last QP, shifted like the plan, starts qrqp's: where the
        # acceleration bound is active along the horizon a cold active set costs many
        # iterations; the QP is strictly convex, so the solution does not change.
        if lam is not None:
            qin["lam_x0"][:], qin["lam_a0"][:] = f.shift_multipliers(*lam)
        else:
            qin["lam_x0"][:], qin["lam_a0"][:] = 0.0, 0.0
        self.lam = None
        for it in range(1, iterations + 1):
            qd.inputs["i0"][:], qd.inputs["i1"][:] = w, p
            qd()
            np.subtract(f.lbg, g_out, out=qin["lba"])
            np.subtract(f.ubg, g_out, out=qin["uba"])
            np.subtract(lbx, w, out=qin["lbx"])
            np.subtract(ubx, w, out=qin["ubx"])
            warm = bool(qin["lam_x0"].any() or qin["lam_a0"].any())
            io = self._qp_io if warm else self._qp_cold_io
            ok, status = self._qp_attempt(io, f"{self.qp_solver}: ")
            if not ok and warm:
                # A warm active set from a noisy step can leave qrqp without a search
                # direction: solve it cold (as without warm start) before the OSQP retry.
                qin["lam_x0"][:], qin["lam_a0"][:] = 0.0, 0.0
                io = self._qp_cold_io
                ok, cold_status = self._qp_attempt(io, f"{self.qp_solver} cold: ")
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
                if ok and (gap := _qp_violation(sol, qp_args)) > QP_FEAS_TOL:
                    ok = False
                    status += f" (constraints violated by {gap:.3g})"
            if not ok:
                return BackendResult(w, False, status, it, guess)
            qin["lam_x0"][:] = np.asarray(sol["lam_x"]).reshape(-1)
            qin["lam_a0"][:] = np.asarray(sol["lam_a"]).reshape(-1)
            self.lam = (qin["lam_x0"].copy(), qin["lam_a0"].copy())
            dw = np.asarray(sol["x"]).reshape(-1)
            w = w + dw
            if np.max(np.abs(dw)) < 1e-6:
                return BackendResult(w, True, status, it, guess)
        return BackendResult(w, True, status, iterations, guess)

    def _qp_attempt(self, qp_io: Buffered, label: str) -> tuple[bool, str]:
        """Solve the RTI QP held in the buffers; success and status."""
        qin = qp_io.inputs
        qp_io()
        if self._compiled:
            from tracker.rti_c import qp_outcome

            ok, message = qp_outcome(qp_io.ret())
        else:
            stats = qp_io.stats()
            ok, message = bool(stats.get("success", False)), stats.get("return_status", "unknown")
        status = f"{label}{message}"
        if ok:
            # qrqp can report success on a step that breaks the QP's own constraints: check.
            dw = qp_io.outputs["x"]
            self._adw_io.inputs["i1"][:] = dw
            self._adw_io()
            adw = self._adw_io.outputs["o0"]
            gap = float(np.max(np.concatenate(
                [[0.0], qin["lbx"] - dw, dw - qin["ubx"], qin["lba"] - adw,
                 adw - qin["uba"]])))  # NaN propagates
            if not math.isfinite(gap):
                gap = math.inf
            if gap > QP_FEAS_TOL:
                ok = False
                status += f" (constraints violated by {gap:.3g})"
        return ok, status


class RtiCBackend:
    """The RTI step compiled from generated C, called in one crossing per control step.

    Parameters
    ----------
    formulation
        The problem.
    settings
        As for :class:`RtiBackend` (qp_solver 'qrqp').
    cache
        The cache directory of the compiled library (default
        :func:`tracker.codegen.cache_dir`).
    """

    def __init__(self, formulation: Formulation, settings: TrackerSettings,
                 cache: Path | None = None) -> None:
        from tracker.rti_c import compiled

        self.formulation = formulation
        self.warmup_iterations = settings.rti_warmup_iterations
        functions = rti_functions(formulation, settings)
        funs, self.library, self.c_step = compiled(formulation, functions, settings, cache)
        """The compiled library and its step (:class:`tracker.rti_c.CStep`)."""
        formulation.use_model(funs["F"])
        self.chain = RtiBackend(formulation, settings, functions, compiled=funs)
        """The Python chain that redoes a step failed in C (and adds the OSQP retry)."""
        self.functions = functions

    def reset(self) -> None:
        """Forget the active set."""
        self.chain.reset()

    def solve(self, w_prev: np.ndarray | None, p: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray) -> BackendResult:
        """One step (:meth:`Backend.solve`): warm start and iterations in one C call."""
        from tracker.rti_c import solved_status

        cold = w_prev is None
        iterations = self.warmup_iterations if cold else 1
        lam = None if cold else self.chain.lam
        for arr in (p, lbx, ubx):
            self.c_step.ensure_pinned(arr)
        flag, w, it, codes = self.c_step.iterate(w_prev, p, lbx, ubx, lam, iterations)
        guess = self.c_step.guess_out
        if flag == 0 and (status := solved_status(codes)) is not None:
            self.chain.lam = (self.c_step.lam_x.copy(), self.c_step.lam_a.copy())
            return BackendResult(w, True, status, it, guess.copy())
        # Failed in C: the chain repeats it and adds the OSQP retry.
        return self.chain.iterate(guess.copy(), p, lbx, ubx, iterations, lam)


def make_backend(formulation: Formulation, settings: TrackerSettings) -> Backend:
    """The backend ``settings.solver`` names."""
    if settings.solver == "ipopt":
        return IpoptBackend(formulation, settings.solver_options)
    if settings.solver == "rti":
        return RtiBackend(formulation, settings)
    return RtiCBackend(formulation, settings)
