"""Fault injection: solver limits, NaNs, failing steps, a drifting plant, killed workers,
outputs that cannot be written. Each fault must end in a clear status, never a crash or a
silent success."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner.plan import plan
from planner.settings import PlanSettings, PlanTask
from scenarios.cli import main
from scenarios.jobs.pipeline import run_scenario
from scenarios.jobs.study import RESULTS, read_results
from scenarios.spec.loader import load
from tests.tracker.conftest import drive_line
from tracker.closed_loop import STATUSES, run
from tracker.nmpc import NmpcTracker, StepResult
from tracker.reference import Reference, RefWindow, SampledPath, Slot
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams
from vehicle.simulate import Plant

PARAMS = VehicleParams()
FAST = ("--set", "planner.continuity=g1", "--set", "tracker.solver=rti")
"""CLI overrides for quick real cases: the G1 hybrid plans in ~0.3 s, RTI tracks in ~3 s."""


def _line(length: float = 12.0, ds: float = 0.1) -> SampledPath:
    s = np.arange(0.0, length + ds / 2, ds)
    return SampledPath(s=s, x=s, y=np.zeros_like(s), heading=np.zeros_like(s),
                       curvature=np.zeros_like(s))


def _forward_run(controller: Any, x0: np.ndarray | None = None) -> Any:
    """The forward phase on a 12 m straight line, starting 0.1 m off it."""
    path = _line()
    ref = Reference(path, Slot(x_m=30.0, y_m=0.0, heading_deg=0.0), PARAMS, controller.settings)
    x0 = np.array([0.0, 0.1, 0.0, 0.0, 0.0]) if x0 is None else x0
    return run(ref, controller, Plant(PARAMS, x0), phases=("forward",), envelope=False)


@pytest.fixture(scope="module")
def ipopt15() -> NmpcTracker:
    return NmpcTracker(PARAMS, TrackerSettings(horizon=15))


# ----------------------------------------------------------------- iteration limits


@pytest.mark.parametrize("continuity", ["g1", "g2"])
def test_planner_iteration_limit_is_never_a_silent_success(continuity):
    res = plan(PlanTask.paper(), PlanSettings(model="hybrid", continuity=continuity,
                                              max_iter=2))
    assert not res.success and res.status != "solved"
    assert res.return_status == "Maximum_Iterations_Exceeded"
    assert res.curve is None and math.isnan(res.length_m)
    with pytest.raises(RuntimeError, match=res.status):
        res.raise_for_status()


def test_planner_iteration_limit_is_named_as_such():
    res = plan(PlanTask.paper(), PlanSettings(model="hybrid", continuity="g1", max_iter=2))
    assert res.status == "solver_failed"
    assert "iteration" in res.reason.lower() or "Maximum_Iterations" in res.reason


def test_nmpc_iteration_limit_falls_back_and_stops_the_truck():
    tracker = NmpcTracker(PARAMS, TrackerSettings(horizon=15, solver_options={"max_iter": 1}))
    result = _forward_run(tracker)
    assert result.status == "stopped_after_failures"
    assert "Maximum_Iterations_Exceeded" in result.reason
    s = tracker.settings.max_consecutive_failures
    assert f"{s} consecutive solver failures" in result.reason
    assert result.metrics.fallbacks == s - 1 == int(np.sum(result.fallback))
    assert set(result.step_status) <= {"Maximum_Iterations_Exceeded", "braking"}
    assert not result.parked and np.all(np.isfinite(result.state))


def test_nmpc_tight_iteration_limit_counts_every_fallback():
    # three iterations converge on most steps: the loop goes on and every failure is counted
    tracker = NmpcTracker(PARAMS, TrackerSettings(horizon=15, solver_options={"max_iter": 3},
                                                  max_consecutive_failures=50))
    result = _forward_run(tracker)
    assert result.status in STATUSES
    failed = result.step_status == "Maximum_Iterations_Exceeded"
    assert failed.any()
    np.testing.assert_array_equal(result.fallback, failed)
    assert result.metrics.fallbacks == int(failed.sum())
    assert np.all(np.isfinite(result.inputs)) and np.all(np.isfinite(result.state))


# ----------------------------------------------------------------- NaNs


def _steps(tracker: NmpcTracker, n: int) -> tuple[Any, list[StepResult], np.ndarray]:
    return drive_line(tracker, _line(), Slot(x_m=30.0, y_m=0.0, heading_deg=0.0), n)


@pytest.mark.parametrize("solver", ["ipopt", "rti"])
def test_nan_measurement_is_a_failed_step_with_fallback(solver):
    tracker = NmpcTracker(PARAMS, TrackerSettings(horizon=15, solver=solver))
    phase, done, x = _steps(tracker, 3)
    bad = x.copy()
    bad[1] = math.nan
    window = phase.window(3 * tracker.dt, tracker.N, tracker.dt)
    sr = tracker.step(bad, window, "forward", float(done[-1].u[0]))
    assert not sr.success and sr.fallback and sr.consecutive_failures == 1
    # the previous plan's next input, finite and close to the last one
    assert np.all(np.isfinite(sr.u)) and abs(sr.u[0] - done[-1].u[0]) <= 0.06
    nxt = tracker.step(x, phase.window(4 * tracker.dt, tracker.N, tracker.dt), "forward",
                       float(sr.u[0]))
    assert nxt.success and not nxt.fallback and nxt.consecutive_failures == 0


@pytest.mark.parametrize("solver", ["ipopt", "rti"])
def test_nan_in_the_warm_start_is_dropped_not_applied(solver):
    # shrunk: a NaN anywhere in the stored plan made every later step fail and apply u = NaN
    tracker = NmpcTracker(PARAMS, TrackerSettings(horizon=15, solver=solver))
    phase, done, x = _steps(tracker, 3)
    tracker.stored_plan[tracker.formulation.ix[5, 1]] = math.nan  # y of stage 5
    v = float(done[-1].u[0])
    sr = tracker.step(x, phase.window(3 * tracker.dt, tracker.N, tracker.dt), "forward", v)
    assert np.all(np.isfinite(sr.u)), sr.u
    if not sr.success:  # the failed step brakes within the acceleration limit
        assert sr.fallback and 0.0 <= sr.u[0] <= v and sr.u[1] == 0.0
        assert v - sr.u[0] <= tracker.accel * tracker.dt + 1e-12
    # and the loop recovers at once, from a cold start
    nxt = tracker.step(x, phase.window(4 * tracker.dt, tracker.N, tracker.dt), "forward",
                       float(sr.u[0]))
    assert nxt.success and np.all(np.isfinite(nxt.u))


def test_nan_in_the_dual_warm_start_is_harmless(ipopt15):
    phase, done, x = _steps(ipopt15, 3)
    lam = ipopt15.backend.lam
    assert lam is not None
    ipopt15.backend.lam = (np.full_like(lam[0], math.nan), lam[1])
    sr = ipopt15.step(x, phase.window(0.3, ipopt15.N, ipopt15.dt), "forward",
                      float(done[-1].u[0]))
    assert np.all(np.isfinite(sr.u))
    nxt = ipopt15.step(x, phase.window(0.4, ipopt15.N, ipopt15.dt), "forward", float(sr.u[0]))
    assert nxt.success


# ----------------------------------------------------------------- failure at step k


class FailingAt:
    """A controller that wraps the NMPC and makes chosen steps fail (tracker.Controller).

    ``mode`` "raise": the solver raises at those steps; "nan": the stored warm start is
    poisoned with NaN just before them.
    """

    def __init__(self, inner: NmpcTracker, steps: set[int], mode: str = "raise") -> None:
        self.inner, self.steps, self.mode = inner, steps, mode
        self.settings, self.N, self.dt = inner.settings, inner.N, inner.dt
        self.k = 0

    def reset(self) -> None:
        self.inner.reset()
        self.k = 0

    def step(self, x_meas: Any, ref: RefWindow, phase: str, v_prev: float) -> StepResult:
        k, self.k = self.k, self.k + 1
        if k not in self.steps:
            return self.inner.step(x_meas, ref, phase, v_prev)
        if self.mode == "nan":
            if self.inner.stored_plan is not None:
                self.inner.stored_plan[:] = math.nan
            return self.inner.step(x_meas, ref, phase, v_prev)
        real = self.inner.backend

        class Boom:
            def solve(self, *args: Any) -> Any:
                raise RuntimeError(f"injected at step {k}")

            def reset(self) -> None:
                real.reset()

        self.inner.backend = Boom()
        try:
            return self.inner.step(x_meas, ref, phase, v_prev)
        finally:
            self.inner.backend = real


@pytest.mark.parametrize("fail_at", [{0}, {25}, {25, 26, 27}, {10, 40}])
def test_injected_failure_at_step_k_falls_back_and_loop_completes(ipopt15, fail_at):
    result = _forward_run(FailingAt(ipopt15, fail_at))
    assert result.status == "not_parked"  # forward only: completes, no reverse leg
    assert "forward" in result.phase_end
    assert np.flatnonzero(result.fallback).tolist() == sorted(fail_at)
    assert result.metrics.fallbacks == len(fail_at)
    for k in fail_at:
        assert result.step_status[k] == f"exception: injected at step {k}"
    assert np.all(np.isfinite(result.inputs))
    assert abs(result.state[-1, 1]) < 0.05  # still on the line
    dv = np.diff(np.concatenate([[0.0], result.inputs[:, 0]]))
    assert np.max(np.abs(dv)) <= PARAMS.max_accel_mps2 * ipopt15.dt + 1e-6


def test_poisoned_warm_start_mid_run_does_not_reach_the_plant(ipopt15):
    result = _forward_run(FailingAt(ipopt15, {20}, mode="nan"))
    assert np.all(np.isfinite(result.inputs)) and np.all(np.isfinite(result.state))
    assert result.status == "not_parked" and "forward" in result.phase_end
    assert result.metrics.fallbacks <= 1
    assert abs(result.state[-1, 1]) < 0.05


# ----------------------------------------------------------------- a drifting plant


@pytest.mark.parametrize("mismatch", ["trailer_wheelbase_scale=1.6",
                                      "coupling_offset_scale=10"])
def test_large_model_mismatch_is_an_honest_not_parked(mismatch):
    scenario = load("paper-perpendicular", ("planner.continuity=g1", "tracker.solver=rti",
                                            f"plant.mismatch.{mismatch}"))
    outcome = run_scenario(scenario)
    assert outcome.plan.success
    tr = outcome.tracking
    assert tr is not None
    assert tr.status == "not_parked" and not tr.parked and not tr.success
    failed = [k for k, ok in tr.checks.items() if not ok]
    assert failed and tr.reason == f"failed checks: {', '.join(failed)}"
    assert outcome.status == "not_parked" and outcome.reason == tr.reason
    with pytest.raises(RuntimeError, match="tracking not_parked: failed checks"):
        tr.raise_for_status()


# ----------------------------------------------------------------- a killed study worker


def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out += [int(c) for c in text]
    return out


def _loky_workers(pid: int) -> list[int]:
    workers = []
    for child in _children(pid):
        try:
            cmd = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if b"LokyProcess" in cmd:
            workers.append(child)
    return workers


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
def test_killed_study_worker_then_resume_loses_and_duplicates_nothing(tmp_path):
    out = tmp_path / "study"
    argv = ["study", "--vary", "start.heading_deg=0,10,20,30", "--workers", "2", *FAST,
            "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "scenarios.cli", *argv], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # wait for the first finished case, then kill a worker busy with another one
        deadline = time.monotonic() + 240.0
        while not _lines(out / RESULTS) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        workers = _loky_workers(proc.pid)
        assert proc.poll() is None and workers, "the study ended before a worker could be killed"
        for w in workers[:1]:
            subprocess.run(["kill", f"-{signal.SIGKILL.value}", str(w)], check=True)
        _, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, err
    assert "--resume" in err and "unfinished" in err
    before = _lines(out / RESULTS)
    assert 1 <= len(before) < 4
    done_before = read_results(out / RESULTS)

    assert main([*argv, "--resume"]) == 0
    after = _lines(out / RESULTS)
    assert after[: len(before)] == before  # nothing rewritten
    ids = [json.loads(line)["case_id"] for line in after]
    assert len(ids) == len(set(ids)) == 4  # nothing lost, nothing twice
    records = read_results(out / RESULTS)
    for cid, rec in done_before.items():
        assert records[cid] == rec
    assert sorted(r["varied"]["start.heading_deg"] for r in records.values()) == [0, 10, 20, 30]
    assert all(r["status"] == "parked" for r in records.values())
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 5  # header and four cases


# ----------------------------------------------------------------- unwritable outputs


@pytest.fixture
def no_solves(monkeypatch):
    """Any solve fails the test: the output checks must come first."""
    def forbidden(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("a solve started before the output path was checked")

    import scenarios.commands.paper
    import scenarios.commands.plan
    import scenarios.jobs.pipeline
    import scenarios.jobs.study

    monkeypatch.setattr(scenarios.commands.plan, "plan", forbidden)
    monkeypatch.setattr(scenarios.jobs.pipeline, "run_scenario", forbidden)
    monkeypatch.setattr(scenarios.jobs.pipeline, "run_case", forbidden)
    monkeypatch.setattr(scenarios.jobs.study, "run_study", forbidden)
    monkeypatch.setattr(scenarios.commands.paper, "reproduce", forbidden)


def _blocked(tmp_path: Path) -> tuple[Path, Path]:
    """A directory path that cannot be created (its parent is a file), and that file.

    Works as root too, where permission bits do not stop writes."""
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    return blocker / "out", blocker


@pytest.mark.parametrize("command", [
    ["plan", *FAST],
    ["track", *FAST],
    ["study", "--vary", "start.heading_deg=0,10", "--workers", "1", *FAST],
    ["paper"],
])
@pytest.mark.parametrize("which", ["below-a-file", "is-a-file"])
def test_unwritable_out_exits_2_before_any_solve(tmp_path, capsys, no_solves, command, which):
    below, blocker = _blocked(tmp_path)
    target = below if which == "below-a-file" else blocker
    assert main([*command, "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("semipark: error: --out ") and str(target) in err
    assert "cannot write there" in err and "Traceback" not in err


@pytest.mark.parametrize("command", [["plan", *FAST], ["track", *FAST], ["paper"]])
def test_unwritable_json_exits_2_before_any_solve(tmp_path, capsys, no_solves, command):
    below, _ = _blocked(tmp_path)
    code = main([*command, "--out", str(tmp_path / "ok"), "--json", str(below / "s.json")])
    assert code == 2
    err = capsys.readouterr().err
    assert "semipark: error:" in err and "cannot write there" in err
    assert "Traceback" not in err
