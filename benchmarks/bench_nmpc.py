"""NMPC step time: semipark (IPOPT, RTI, RTI in C) against do-mpc, same model, horizon, cost.

do-mpc is what a user would otherwise pick; it runs in its default configuration (orthogonal
collocation on finite elements, Radau, degree 2, IPOPT with MUMPS). Every controller drives
the same plant (the shared CVODES simulator) along the same reference in closed loop, so the
step times are measured on the problems each controller actually meets, and the tracking
errors can be compared at the same time. The controllers run in lockstep (one step each, in
turn), so load on the machine slows all alike; the ratios, not the absolute times, are the
result.

    .venv/bin/python benchmarks/bench_nmpc.py                # forward leg, start heading 0°
    .venv/bin/python benchmarks/bench_nmpc.py --phase reverse
    .venv/bin/python benchmarks/bench_nmpc.py --sweep        # full manoeuvre table, 0–30°
    .venv/bin/python benchmarks/bench_nmpc.py --noisy        # IPOPT's tail: capped vs not
    .venv/bin/python benchmarks/bench_nmpc.py --flags        # -O0..-O3: build vs step time
    .venv/bin/python benchmarks/bench_nmpc.py --yard dock-alley  # clearance lines on vs off
    .venv/bin/python benchmarks/bench_nmpc.py --ipopt-variants dock-alley  # IPOPT options

``rti-c`` is timed in the same lockstep; afterwards its recorded case is exported
(``semipark export-tracker``'s package), built and replayed by the C case runner, whose own
step times are printed beside (same inputs, no Python around the step).

Requires the ``bench`` extra (``pip install -e .[bench]``) for do-mpc.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import subprocess
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from tracker.backends import WARM_MAX_ITER, IpoptBackend
from tracker.closed_loop import run
from tracker.compiler import find_compiler
from tracker.metrics import point_to_polyline_distance
from tracker.nmpc import CAPPED_APPLIED, NmpcTracker
from tracker.paths import clothoid_path
from tracker.reference import PhaseReference, Reference, Slot
from tracker.rti_export import record_case, write_case_csv, write_package
from tracker.settings import InputWeights, TrackerSettings
from vehicle.kinematics import dynamics, trailer_axle
from vehicle.params import VehicleParams
from vehicle.simulate import Mismatch, Noise, Plant


def _bench_settings(solver: str) -> TrackerSettings:
    # do-mpc's terminal cost cannot see the inputs: drop R_t on both sides for an equal cost.
    base = TrackerSettings(solver=solver)
    w = base.weights
    no_rt = {name: dataclasses.replace(getattr(w, name), R_t=InputWeights())
             for name in ("forward", "straighten", "reverse")}
    return dataclasses.replace(base, weights=dataclasses.replace(w, **no_rt))


class DoMpcTracker:
    """The same OCP in do-mpc: same model function, horizon, step, weights and bounds.

    Differences: do-mpc discretises by collocation (its default) instead of RK4 shooting, and
    the acceleration limit |Δv| <= a dt is only penalised (do-mpc has no constraint on input
    changes); the acceleration *weight* is the same (do-mpc's rterm on Δv).
    """

    def __init__(self, params: VehicleParams, settings: TrackerSettings, phase: str) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc

        self.N, self.dt = settings.horizon, settings.dt_s
        w = settings.weights.for_phase(phase)
        model = do_mpc.model.Model("continuous")
        names = ("px", "py", "th0", "th1", "delta")
        xs = [model.set_variable("_x", n) for n in names]
        v = model.set_variable("_u", "v")
        dd = model.set_variable("_u", "delta_dot")
        ref = model.set_variable("_tvp", "ref", shape=(9, 1))  # tractor 3, trailer 3, ψ, δ, v
        xdot = dynamics(ca.vertcat(*xs), ca.vertcat(v, dd), ca.DM(params.lengths))
        for i, n in enumerate(names):
            model.set_rhs(n, xdot[i])
        model.setup()
        _, a, L1 = (float(c) for c in params.lengths)
        px, py, th0, th1, delta = xs

        def err(q: tuple[float, ...]) -> Any:
            ax = px + a * ca.cos(th0) - L1 * ca.cos(th1)
            ay = py + a * ca.sin(th0) - L1 * ca.sin(th1)
            total = 0
            terms = []
            for (qx, qy, th), r0 in (((px, py, th0), 0), ((ax, ay, th1), 3)):
                c, s = ca.cos(ref[r0 + 2]), ca.sin(ref[r0 + 2])
                dx, dy = qx - ref[r0], qy - ref[r0 + 1]
                terms += [c * dx + s * dy, -s * dx + c * dy, th - ref[r0 + 2]]
            terms += [th0 - th1 - ref[6], delta - ref[7]]
            for weight, e in zip(q, terms, strict=True):
                total = total + weight * e**2
            return total

        rp = w.R_p
        lterm = err(w.Q_p.as_tuple()) + rp.speed * (v - ref[8]) ** 2 + rp.steer_rate * dd**2
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = self.N
        mpc.settings.t_step = self.dt
        mpc.settings.supress_ipopt_output()
        mpc.set_objective(lterm=lterm, mterm=err(w.Q_t.as_tuple()))
        mpc.set_rterm(v=rp.accel / self.dt**2, delta_dot=0.0)
        dmax, rate = params.max_steer_rad, params.max_steer_rate_radps
        mpc.bounds["lower", "_x", "delta"] = -dmax
        mpc.bounds["upper", "_x", "delta"] = dmax
        mpc.bounds["lower", "_u", "delta_dot"] = -rate
        mpc.bounds["upper", "_u", "delta_dot"] = rate
        fwd, rev = settings.speed_limits_mps(params)  # semipark's own hard bounds
        vmax = fwd if phase != "reverse" else rev
        mpc.bounds["lower", "_u", "v"] = 0.0 if phase != "reverse" else -vmax
        mpc.bounds["upper", "_u", "v"] = vmax if phase != "reverse" else 0.0
        hmax = math.radians(params.max_hitch_deg)
        mpc.set_nl_cons("hitch_hi", th0 - th1, ub=hmax)
        mpc.set_nl_cons("hitch_lo", th1 - th0, ub=hmax)
        self._tvp = mpc.get_tvp_template()
        self._window: Any = None

        def tvp_fun(_t: float) -> Any:
            win = self._window
            if win is None:  # do-mpc probes the function once at set-up
                return self._tvp
            for k in range(self.N + 1):
                speed = win.speed[min(k, self.N - 1)]
                self._tvp["_tvp", k, "ref"] = np.concatenate(
                    [win.tractor[k], win.trailer[k], [win.hitch[k], win.steer[k], speed]])
            return self._tvp

        mpc.set_tvp_fun(tvp_fun)
        mpc.setup()
        self.mpc = mpc
        self._started = False

    def step(self, x_meas: np.ndarray, window: Any) -> np.ndarray:
        self._window = window
        if not self._started:
            self.mpc.x0 = x_meas
            self.mpc.set_initial_guess()
            self._started = True
        return np.asarray(self.mpc.make_step(x_meas.reshape(-1, 1))).reshape(-1)


StepFn = Callable[[np.ndarray, Any, float], np.ndarray]


def _do_mpc_step(dm: DoMpcTracker) -> StepFn:
    def step(x: np.ndarray, window: Any, _v: float) -> np.ndarray:
        return dm.step(x, window)
    return step


def _semipark_step(tracker: NmpcTracker, phase: str) -> StepFn:
    def step(x: np.ndarray, window: Any, v: float) -> np.ndarray:
        return tracker.step(x, window, phase, v).u
    return step


def _closed_loops(steps: dict[str, StepFn], phase_ref: PhaseReference,
                  plants: dict[str, Plant], N: int, dt: float,
                  extra_s: float = 2.0) -> dict[str, dict[str, Any]]:
    """All controllers in lockstep, each on its own plant: load on the machine that comes and
    goes hits every controller alike, so the ratios stay meaningful."""
    out: dict[str, dict[str, Any]] = {
        name: {"times": [], "states": [plants[name].state.copy()], "v": 0.0} for name in steps}
    tau = 0.0
    while tau < phase_ref.duration + extra_s:
        window = phase_ref.window(tau, N, dt)
        for name, step in steps.items():
            rec, plant = out[name], plants[name]
            x_meas = plant.measure()
            t0 = time.perf_counter()
            u = step(x_meas, window, rec["v"])
            rec["times"].append(time.perf_counter() - t0)
            plant.step(u, dt)
            rec["states"].append(plant.state.copy())
            rec["v"] = float(u[0])
        tau += dt
    for rec in out.values():
        rec["times"], rec["states"] = np.array(rec["times"]), np.array(rec["states"])
    return out


def _errors(phase: str, states: np.ndarray, reference: Reference) -> dict[str, float]:
    if phase == "forward":
        path = np.column_stack([reference.path.x, reference.path.y])
        d = point_to_polyline_distance(states[:, :2], path)
        g = reference.goal
        end = states[-1]
        return {"max_err_m": float(d.max()), "rms_err_m": float(np.sqrt(np.mean(d**2))),
                "end_pos_m": math.hypot(end[0] - g["x"], end[1] - g["y"]),
                "end_head_deg": math.degrees(end[2] - g["heading"])}
    axle = trailer_axle(states, reference.lengths)
    lat = np.abs(reference.slot.lateral(axle))
    end = states[-1]
    return {"max_err_m": float(lat.max()), "rms_err_m": float(np.sqrt(np.mean(lat**2))),
            "end_pos_m": float(abs(reference.slot.station(axle[-1]) - reference.stop_station)),
            "end_head_deg": math.degrees(end[3] - reference.slot.heading_rad)}


def compare(heading_deg: float, phase: str) -> dict[str, Any]:
    """One closed-loop phase per controller; print step times, ratios and errors; return them."""
    params = VehicleParams()
    path = clothoid_path(start=(-10.0, 10.0, heading_deg))
    settings = _bench_settings("ipopt")
    reference = Reference(path, Slot(), params, settings)
    if phase == "forward":
        h = math.radians(heading_deg)
        x0 = np.array([-10.0, 10.0, h, h, 0.0])
    else:  # lined up in front of the slot, 5 cm off the line and 1° skewed: a real correction
        g = reference.goal
        th = g["heading"] + math.radians(1.0)
        x0 = np.array([g["x"] + 0.05, g["y"] + 10.0, th, th, 0.0])
    phase_ref = reference.phase(phase, x0)
    trackers = {name: NmpcTracker(params, _bench_settings(solver))
                for name, solver in (("semipark-ipopt", "ipopt"), ("semipark-rti", "rti"),
                                     ("semipark-rti-c", "rti-c"))}
    steps = {name: _semipark_step(tracker, phase) for name, tracker in trackers.items()}
    steps["do-mpc"] = _do_mpc_step(DoMpcTracker(params, settings, phase))
    plants = {name: Plant(params, x0) for name in steps}
    with record_case(trackers["semipark-rti-c"]) as rows:
        results = _closed_loops(steps, phase_ref, plants, settings.horizon, settings.dt_s)
    with tempfile.TemporaryDirectory() as tmp:
        program = exported_program_times(trackers["semipark-rti-c"], rows, Path(tmp))
    for rec in results.values():
        rec.update(_errors(phase, rec["states"], reference))
    base = float(np.median(results["do-mpc"]["times"]))
    print(f"phase {phase}, start heading {heading_deg:g}°, horizon {settings.horizon} × "
          f"{settings.dt_s} s, {len(results['do-mpc']['times'])} steps")
    print(f"{'controller':16s} {'median ms':>9s} {'p99 ms':>8s} {'max ms':>8s} {'speed-up':>8s} "
          f"{'max err m':>9s} {'rms err m':>9s} {'end pos m':>9s} {'end head°':>9s}")
    summary: dict[str, Any] = {"phase": phase, "heading_deg": heading_deg,
                               "steps": len(results["do-mpc"]["times"]), "controllers": {}}
    for name, r in results.items():
        t = r["times"] * 1e3
        print(f"{name:16s} {np.median(t):9.2f} {np.percentile(t, 99):8.2f} {t.max():8.2f} "
              f"{base * 1e3 / np.median(t):8.1f} {r['max_err_m']:9.4f} {r['rms_err_m']:9.4f} "
              f"{r['end_pos_m']:9.4f} {r['end_head_deg']:9.3f}")
        summary["controllers"][name] = {
            "median_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99)),
            "max_ms": float(t.max()), "speedup_vs_do_mpc": float(base * 1e3 / np.median(t)),
            "max_err_m": r["max_err_m"], "rms_err_m": r["rms_err_m"]}
    t = program["times_us"] * 1e-3
    print(f"{'exported C':16s} {np.median(t):9.2f} {np.percentile(t, 99):8.2f} {t.max():8.2f} "
          f"{base * 1e3 / np.median(t):8.1f}   (its own timer, same case replayed; max |Δu| "
          f"against semipark-rti-c {program['max_abs_du']:.2g})")
    summary["controllers"]["exported-c"] = {
        "median_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99)),
        "max_ms": float(t.max()), "speedup_vs_do_mpc": float(base * 1e3 / np.median(t)),
        "max_abs_du": program["max_abs_du"]}
    return summary


def exported_program_times(tracker: NmpcTracker, rows: list[Any], out: Path,
                           cflags: str | None = None) -> dict[str, Any]:
    """Export ``tracker``, build its case runner (``make``), replay ``rows``; its step times
    [µs], its largest input difference from the recording and the build time [s]."""
    write_package(tracker, out)
    write_case_csv(rows, out / "case.csv", tracker.formulation.n_params)
    cmd = ["make", "-s", "-C", str(out), f"CC={' '.join(find_compiler())}"]
    if cflags is not None:
        cmd.append(f"CFLAGS={cflags} -ffp-contract=off")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    build_s = time.perf_counter() - t0
    proc = subprocess.run([str(out / "run_case"), str(out / "case.csv"), "-v"], check=True,
                          capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    times = np.array([float(line.split("time_us ")[1].split()[0]) for line in lines
                      if line.startswith("step ")])
    last = dict(zip(lines[-1].split()[::2], lines[-1].split()[1::2], strict=True))
    return {"times_us": times, "max_abs_du": float(last["max_abs_du"]), "build_s": build_s}


def flags_study() -> None:
    """Compile time against step time of the generated C, per optimisation level: the
    exported case runner replays one recorded forward leg (pure C, no Python around it)."""
    params = VehicleParams()
    settings = _bench_settings("rti")
    tracker = NmpcTracker(params, settings)
    reference = Reference(clothoid_path(start=(-10.0, 10.0, 0.0)), Slot(), params, settings)
    with record_case(tracker) as rows:
        run(reference, tracker, Plant(params, np.array([-10.0, 10.0, 0.0, 0.0, 0.0])),
            phases=("forward",), envelope=False)
    print(f"generated C of the RTI step, {len(rows)} recorded forward steps replayed")
    print(f"{'flags':6s} {'build s':>8s} {'median us':>10s} {'p99 us':>8s}")
    for flags in ("-O0", "-O1", "-O2", "-O3"):
        with tempfile.TemporaryDirectory() as tmp:
            r = exported_program_times(tracker, rows, Path(tmp), flags)
        print(f"{flags:6s} {r['build_s']:8.1f} {np.median(r['times_us']):10.1f} "
              f"{np.percentile(r['times_us'], 99):8.1f}", flush=True)


def sweep(solvers: tuple[str, ...]) -> None:
    """The full manoeuvre for start headings 0–30°, nominal and mismatch + noise."""
    params = VehicleParams()
    cols = ("xt_max", "xt_rms", "fwd_pos", "fwd_head", "lat", "head", "stop", "hitch_max",
            "med_ms", "p99_ms", "fb", "clear")
    header = " ".join(f"{c:>8s}" for c in cols)
    print(f"{'solver':6s} {'case':7s} {'hdg':>3s} {'status':10s} {header}")
    for solver in solvers:
        settings = TrackerSettings(solver=solver)
        tracker = NmpcTracker(params, settings)
        for case in ("nominal", "mm+noise"):
            for heading in (0.0, 10.0, 20.0, 30.0):
                reference = Reference(clothoid_path(start=(-10.0, 10.0, heading)), Slot(),
                                      params, settings)
                h = math.radians(heading)
                x0 = np.array([-10.0, 10.0, h, h, 0.0])
                if case == "nominal":
                    plant = Plant(params, x0)
                else:
                    plant = Plant(params, x0, mismatch=Mismatch(trailer_wheelbase_scale=1.1),
                                  noise=Noise(position_m=0.02, heading_deg=0.2),
                                  seed=int(heading))
                result = run(reference, tracker, plant)
                m = result.metrics
                vals = (m.forward_max_cross_track_m, m.forward_rms_cross_track_m,
                        m.forward_end_position_error_m, m.forward_end_heading_error_deg,
                        m.final_lateral_error_m, m.final_heading_error_deg, m.final_stop_error_m,
                        m.max_hitch_deg, m.step_time_median_ms, m.step_time_p99_ms,
                        m.fallbacks, m.min_wall_clearance_m)
                print(f"{solver:6s} {case:7s} {heading:3.0f} {result.status:10s} "
                      + " ".join(f"{v:8.4f}" if isinstance(v, float) else f"{v:8d}" for v in vals),
                      flush=True)


def noisy(repeats: int = 2) -> None:
    """IPOPT's step-time tail under mismatch and noise: the default (warm steps capped at
    :data:`tracker.backends.WARM_MAX_ITER` iterations) beside the same NMPC with a cap of 10
    and uncapped (the cap raised to the 100 of max_iter).

    All run the full manoeuvre from each start heading on the same seeded plant, one after
    the other and in alternating order (ABBA over ``repeats``), so machine load falls on
    all alike; the ratios are the result.
    """
    params = VehicleParams()
    settings = TrackerSettings(solver="ipopt")
    trackers = {"capped": NmpcTracker(params, settings)}
    for name, cap in (("cap10", 10), ("uncapped", 100)):  # 100: max_iter, never reached
        tracker = NmpcTracker(params, settings)
        tracker.backend = IpoptBackend(tracker.formulation, settings.solver_options,
                                       warm_max_iter=cap)
        trackers[name] = tracker
    variants = ("uncapped", "cap10", "capped")
    print(f"{'hdg':>3s} {'variant':9s} {'status':8s} {'med_ms':>7s} {'p99_ms':>7s} "
          f"{'max_ms':>7s} {'it_p99':>6s} {'it_max':>6s} {'capped':>6s} {'fb':>3s} "
          f"{'lat_m':>7s} {'head°':>7s}")
    for heading in (0.0, 10.0, 20.0, 30.0):
        times: dict[str, list[np.ndarray]] = {k: [] for k in variants}
        for rep in range(repeats):
            order = list(variants) if rep % 2 == 0 else list(reversed(variants))
            for name in order:
                settings = trackers[name].settings
                reference = Reference(clothoid_path(start=(-10.0, 10.0, heading)), Slot(),
                                      params, settings)
                h = math.radians(heading)
                plant = Plant(params, np.array([-10.0, 10.0, h, h, 0.0]),
                              mismatch=Mismatch(trailer_wheelbase_scale=1.1),
                              noise=Noise(position_m=0.02, heading_deg=0.2), seed=int(heading))
                result = run(reference, trackers[name], plant, envelope=False)
                t = result.solve_time_s * 1e3
                times[name].append(t)
                m, it = result.metrics, result.iterations
                capped = int(np.sum(result.step_status == CAPPED_APPLIED))
                print(f"{heading:3.0f} {name:9s} {result.status:8s} {np.median(t):7.2f} "
                      f"{np.percentile(t, 99):7.2f} {t.max():7.2f} "
                      f"{np.percentile(it, 99):6.1f} {it.max():6d} {capped:6d} "
                      f"{m.fallbacks:3d} {m.final_lateral_error_m:7.4f} "
                      f"{m.final_heading_error_deg:7.3f}", flush=True)
        p99 = {k: np.mean([np.percentile(t, 99) for t in v]) for k, v in times.items()}
        print(f"{heading:3.0f} p99 capped / uncapped = {p99['capped'] / p99['uncapped']:.2f}, "
              f"capped / cap10 = {p99['capped'] / p99['cap10']:.2f}; capped p99 "
              f"{', '.join(f'{np.percentile(t, 99):.2f}' for t in times['capped'])} ms")


YARD_CASES = (("ipopt", 0), ("ipopt", 2), ("rti-c", 0), ("rti-c", 2))
"""(solver, clearance_pieces) of the --yard comparison: without and with the lines."""


def yard_constraints(scenario: str, overrides: tuple[str, ...] = ()) -> None:
    """Step times of a bundled yard scenario with the NMPC's clearance lines off and on,
    per backend, one process, the runs interleaved by backend (load slows them alike).
    Re-planning is off so each run drives the same plan. Step times are this process's CPU
    time (:attr:`NmpcTracker.clock`): on a shared machine wall time mostly measures the others."""
    from scenarios import load, run_scenario

    NmpcTracker.clock = staticmethod(time.process_time)
    rows = {}
    for solver, pieces in YARD_CASES:
        outcome = run_scenario(load(scenario, [*overrides, f"tracker.solver={solver}",
                                               f"tracker.clearance_pieces={pieces}",
                                               "tracker.replan=never"]))
        tr = outcome.tracking
        if tr is None:
            print(f"{solver:6s} pieces {pieces}: plan {outcome.status}")
            continue
        times = tr.solve_time_s * 1e3
        rows[(solver, pieces)] = times
        clearance = tr.clearance.min_m if tr.clearance is not None else math.nan
        print(f"{solver:6s} pieces {pieces}: CPU median {np.median(times):.3f} ms, p99 "
              f"{np.percentile(times, 99):.3f} ms, max {times.max():.2f} ms, fallbacks "
              f"{int(tr.fallback.sum())}, driven clearance {clearance:.3f} m, {tr.status}")
    for solver in ("ipopt", "rti-c"):
        if (solver, 0) in rows and (solver, 2) in rows:
            on, off = rows[(solver, 2)], rows[(solver, 0)]
            print(f"{solver:6s} with / without lines: median "
                  f"{np.median(on) / np.median(off):.2f}, p99 "
                  f"{np.percentile(on, 99) / np.percentile(off, 99):.2f}")


IPOPT_VARIANTS: dict[str, tuple[dict[str, Any], int]] = {
    "default": ({}, WARM_MAX_ITER),
    "uncapped": ({}, 100),
    "cap3": ({}, 3),
    "spral": ({"linear_solver": "spral"}, WARM_MAX_ITER),
    "adaptive-mu": ({"mu_strategy": "adaptive"}, WARM_MAX_ITER),
    "no-soc": ({"max_soc": 0}, WARM_MAX_ITER),
    "no-scaling": ({"nlp_scaling_method": "none"}, WARM_MAX_ITER),
    "limited-memory": ({"hessian_approximation": "limited-memory"}, WARM_MAX_ITER),
}
"""(IPOPT options over the backend's, warm iteration cap) of the --ipopt-variants replay."""


def _record_ipopt_steps(scenario: str, overrides: tuple[str, ...]) -> tuple[Any, list[Any]]:
    """Run ``scenario`` in closed loop with the ``ipopt`` backend (re-planning off) and
    record every solve: (w_prev, p, lbx, ubx, the input applied). The process's tracker of
    the scenario is built here first, so the run uses it and its backend is observed."""
    from scenarios import load, run_scenario, tracker_settings
    from scenarios.jobs.pipeline import drives_legs, tracker_for

    case = load(scenario, [*overrides, "tracker.solver=ipopt", "tracker.replan=never"])
    settings = tracker_settings(case)
    tracker = tracker_for(case.vehicle_params(),
                          settings.for_legs() if drives_legs(case) else settings)
    backend = tracker.backend
    solve = backend.solve
    steps: list[Any] = []

    def recording(w_prev: Any, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray) -> Any:
        result = solve(w_prev, p, lbx, ubx)
        steps.append((None if w_prev is None else w_prev.copy(), p.copy(), lbx, ubx,
                      result.w[tracker.formulation.iu[0]].copy()))
        return result

    backend.solve = recording  # type: ignore[method-assign]
    try:
        outcome = run_scenario(case)
    finally:
        del backend.solve
    status = outcome.tracking.status if outcome.tracking is not None else outcome.status
    print(f"{scenario}: {len(steps)} IPOPT steps recorded ({status}), clearance pieces "
          f"{settings.clearance_pieces}")
    return tracker, steps


def ipopt_variants(scenario: str, overrides: tuple[str, ...] = (),
                   names: tuple[str, ...] = tuple(IPOPT_VARIANTS)) -> None:
    """IPOPT options and iteration caps on the same problems: the steps of one closed-loop
    run of ``scenario`` (default backend) are replayed by every variant in lockstep (each
    step solved by all in turn, each variant warm from its own multipliers), timed in this
    process's CPU time, so load slows all alike; the ratios to ``default`` are the result."""
    tracker, steps = _record_ipopt_steps(scenario, overrides)
    f = tracker.formulation
    options = dict(tracker.settings.solver_options)
    backends = {n: IpoptBackend(f, {**options, **IPOPT_VARIANTS[n][0]},
                                warm_max_iter=IPOPT_VARIANTS[n][1]) for n in names}
    rows: dict[str, dict[str, list[Any]]] = {n: {"t": [], "it": [], "ok": [], "du": []}
                                             for n in names}
    for w_prev, p, lbx, ubx, u_run in steps:
        for name, backend in backends.items():
            if w_prev is None:
                backend.reset()
            t0 = time.process_time()
            result = backend.solve(w_prev, p, lbx, ubx)
            row = rows[name]
            row["t"].append(time.process_time() - t0)
            row["it"].append(result.iterations)
            row["ok"].append(result.success)
            row["du"].append(float(np.max(np.abs(result.w[f.iu[0]] - u_run)))
                             if result.success else math.nan)
    base = np.array(rows[names[0]]["t"]) * 1e3
    print(f"{'variant':15s} {'med ms':>7s} {'p99 ms':>7s} {'max ms':>7s} {'med ×':>6s} "
          f"{'p99 ×':>6s} {'it p99':>6s} {'it max':>6s} {'failed':>6s} {'max|Δu|':>8s}  "
          f"(CPU time; × against {names[0]})")
    for name, row in rows.items():
        t, it = np.array(row["t"]) * 1e3, np.array(row["it"])
        du = np.array(row["du"])
        print(f"{name:15s} {np.median(t):7.2f} {np.percentile(t, 99):7.2f} {t.max():7.2f} "
              f"{np.median(t) / np.median(base):6.2f} "
              f"{np.percentile(t, 99) / np.percentile(base, 99):6.2f} "
              f"{np.percentile(it, 99):6.0f} {it.max():6d} {len(t) - int(np.sum(row['ok'])):6d} "
              f"{np.nanmax(du) if np.isfinite(du).any() else math.nan:8.2g}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--heading", type=float, default=0.0, help="start heading [deg]")
    parser.add_argument("--phase", choices=("forward", "reverse"), default="forward")
    parser.add_argument("--sweep", action="store_true", help="full-manoeuvre table instead")
    parser.add_argument("--solvers", default="ipopt,rti", help="for --sweep")
    parser.add_argument("--noisy", action="store_true",
                        help="IPOPT's tail under mismatch and noise, capped vs uncapped")
    parser.add_argument("--json", type=Path, default=None, help="write the comparison as JSON")
    parser.add_argument("--flags", action="store_true",
                        help="compile time and step time of the generated C per -O level")
    parser.add_argument("--yard", default=None, metavar="SCENARIO",
                        help="a bundled yard scenario: step times with the clearance lines "
                             "off and on, per backend")
    parser.add_argument("--ipopt-variants", default=None, metavar="SCENARIO",
                        help="a bundled yard scenario's IPOPT steps replayed by each of "
                             "IPOPT_VARIANTS (options, caps), CPU time")
    parser.add_argument("--variants", default=",".join(IPOPT_VARIANTS),
                        help="with --ipopt-variants: which (the first is the baseline)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="with --yard / --ipopt-variants: scenario overrides")
    args = parser.parse_args()
    if args.ipopt_variants:
        ipopt_variants(args.ipopt_variants, tuple(args.set), tuple(args.variants.split(",")))
    elif args.yard:
        yard_constraints(args.yard, tuple(args.set))
    elif args.noisy:
        noisy()
    elif args.flags:
        flags_study()
    elif args.sweep:
        sweep(tuple(args.solvers.split(",")))
    else:
        summary = compare(args.heading, args.phase)
        if args.json:
            args.json.write_text(json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    main()
