"""The compiled RTI backend: the same inputs as 'rti', its cache, its compiler errors."""

from __future__ import annotations

import dataclasses
import gc
import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from scenarios.jobs.pipeline import plan_scenario, sampled_path, slot_of
from scenarios.spec.convert import plant as scenario_plant
from scenarios.spec.convert import tracker_settings
from scenarios.spec.loader import bundled_names, load
from tests.tracker.conftest import drive_line, straight_path
from tracker import codegen
from tracker.closed_loop import run
from tracker.nmpc import NmpcTracker
from tracker.reference import Reference, Slot
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams


@pytest.fixture(scope="module")
def planned() -> dict[str, tuple]:
    """Each bundled scenario with its planned path (planned once)."""
    out = {}
    for name in bundled_names():
        scenario = load(name)
        out[name] = (scenario, sampled_path(plan_scenario(scenario)))
    return out


def _loop(scenario, path, solver: str, max_time_s: float):
    settings = tracker_settings(scenario)
    settings = dataclasses.replace(settings, solver=solver, max_time_s=max_time_s)
    params = scenario.vehicle_params()
    tracker = NmpcTracker(params, settings)
    reference = Reference(path, slot_of(scenario), params, settings)
    return tracker, run(reference, tracker, scenario_plant(scenario), envelope=False)


@pytest.mark.parametrize("name", ["paper-perpendicular", "paper-heading-30",
                                  "paper-mismatch-noise"])
def test_rti_c_gives_the_inputs_of_rti_step_by_step(name: str, planned: dict) -> None:
    scenario, path = planned[name]
    # Long enough to leave the cold start behind and meet the noise's warm-start failures.
    _, ref_run = _loop(scenario, path, "rti", 15.0)
    tracker, c_run = _loop(scenario, path, "rti-c", 15.0)
    assert tracker.library is not None and tracker.library.exists()
    assert len(c_run.t) == len(ref_run.t) > 100
    np.testing.assert_allclose(c_run.inputs, ref_run.inputs, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(c_run.state, ref_run.state, rtol=1e-9, atol=1e-9)
    assert list(c_run.step_status) == list(ref_run.step_status)
    assert np.array_equal(c_run.fallback, ref_run.fallback)


def test_rti_c_parks_the_default_scenario(planned: dict) -> None:
    scenario, path = planned["paper-perpendicular"]
    _, result = _loop(scenario, path, "rti-c", 300.0)
    assert result.status == "parked"
    assert result.metrics.fallbacks == 0


def _tiny_functions(scale: float = 2.0) -> list[ca.Function]:
    x = ca.SX.sym("x", 3)
    return [ca.Function("tiny", [x], [scale * ca.sin(x) + ca.sumsqr(x)])]


def _replace(path: Path, data: bytes) -> None:
    """Swap the file's content the way another process would (a loaded library's pages stay
    mapped: writing into it in place would crash this process)."""
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def test_a_corrupted_library_is_rebuilt_not_loaded(tmp_path: Path) -> None:
    funs = _tiny_functions()
    loaded, library = codegen.build(funs, "tiny", tmp_path)
    del loaded
    gc.collect()  # unloads it, so the next load reads the file again
    _replace(library, b"\x7fELF truncated garbage")
    again, rebuilt = codegen.build(funs, "tiny", tmp_path)
    assert rebuilt == library and rebuilt.read_bytes()[:4] == b"\x7fELF"
    assert rebuilt.stat().st_size > 1000
    x = [0.1, -0.2, 0.3]
    assert float(again["tiny"](x)[0]) == pytest.approx(float(funs[0](x)[0]), rel=1e-15)


def test_a_library_answering_differently_is_rebuilt(tmp_path: Path) -> None:
    _, wrong = codegen.build(_tiny_functions(3.0), "tiny", tmp_path)
    right_funs = _tiny_functions(2.0)
    key_path = codegen.build(right_funs, "tiny", tmp_path)[1]
    gc.collect()
    # Plant the other formulation's library under this formulation's name.
    _replace(key_path, wrong.read_bytes())
    loaded, _ = codegen.build(right_funs, "tiny", tmp_path)
    x = [0.4, 0.5, -0.6]
    assert float(loaded["tiny"](x)[0]) == pytest.approx(float(right_funs[0](x)[0]), rel=1e-15)


def test_missing_compiler_is_named(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no compiler on it
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(codegen.CompilerNotFoundError, match=r"none of cc, gcc, clang"):
        codegen.find_compiler()
    monkeypatch.setenv("CC", "no-such-cc -O2")
    with pytest.raises(codegen.CompilerNotFoundError, match=r"CC='no-such-cc -O2' is not on"):
        codegen.find_compiler()
    with pytest.raises(codegen.CompilerNotFoundError, match="no-such-cc"):
        NmpcTracker(VehicleParams(), TrackerSettings(solver="rti-c"))


def test_cc_environment_variable_selects_the_compiler(monkeypatch: pytest.MonkeyPatch) -> None:
    gcc = codegen.find_compiler()[0]
    monkeypatch.setenv("CC", f"{gcc} -g0")
    assert codegen.find_compiler() == [gcc, "-g0"]


def test_cache_directory_follows_the_environment(monkeypatch: pytest.MonkeyPatch,
                                                 tmp_path: Path) -> None:
    monkeypatch.setenv(codegen.CACHE_ENV, str(tmp_path / "c"))
    assert codegen.cache_dir() == tmp_path / "c"
    monkeypatch.delenv(codegen.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert codegen.cache_dir() == tmp_path / "x" / "semipark"


def test_a_step_failed_in_c_is_redone_by_the_python_chain(planned: dict,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    scenario, path = planned["paper-perpendicular"]
    _, ref_run = _loop(scenario, path, "rti", 3.0)
    settings = dataclasses.replace(tracker_settings(scenario), solver="rti-c", max_time_s=3.0)
    params = scenario.vehicle_params()
    tracker = NmpcTracker(params, settings)
    calls = {"c": 0}
    c_step = tracker.backend.c_step

    class Failing:  # the compiled step, failing every third call
        def __getattr__(self, name):
            return getattr(c_step, name)

        def iterate(self, *args):
            calls["c"] += 1
            flag, w, it, codes = c_step.iterate(*args)
            return (4, w, it, codes) if calls["c"] % 3 == 0 else (flag, w, it, codes)

    monkeypatch.setattr(tracker.backend, "c_step", Failing())
    reference = Reference(path, slot_of(scenario), params, settings)
    c_run = run(reference, tracker, scenario_plant(scenario), envelope=False)
    assert calls["c"] >= 30
    np.testing.assert_allclose(c_run.inputs, ref_run.inputs, rtol=1e-9, atol=1e-12)
    assert list(c_run.step_status) == list(ref_run.step_status)


def test_an_unwritable_cache_is_a_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(codegen.CompileError, match=r"cache directory .*file/sub: cannot write"):
        codegen.build(_tiny_functions(), "tiny", blocker / "sub")


def test_the_kkt_memo_applies_to_this_casadi(params: VehicleParams) -> None:
    from tracker import qrqp_memo
    from tracker.rti_c import ROLES

    tracker = NmpcTracker(params, TrackerSettings(solver="rti"))
    cg = ca.CodeGenerator("probe.c")
    for role in ROLES:
        cg.add(tracker.rti_functions[role])
    source = cg.dump()
    patched, applied = qrqp_memo.patch(source, 430)
    assert applied and patched.count("semipark_kkt_same(") == 2  # defined once, used once
    assert qrqp_memo.patch("int main(void) { return 0; }", 430) == (
        "int main(void) { return 0; }", False)


@pytest.fixture(scope="module")
def c_and_python(params: VehicleParams) -> tuple[NmpcTracker, NmpcTracker]:
    """An 'rti-c' and an 'rti' tracker of the default formulation (compiled once)."""
    return (NmpcTracker(params, TrackerSettings(solver="rti-c")),
            NmpcTracker(params, TrackerSettings(solver="rti")))


def _line_steps(tracker: NmpcTracker, params: VehicleParams, bad: str, n: int = 4):
    def spoil(k: int, meas: np.ndarray) -> None:
        if k == n - 2 and bad == "measurement":
            meas[1] = np.nan
        if k == n - 2 and bad == "plan":
            tracker.stored_plan[tracker.formulation.ix[5, 1]] = np.nan  # y of stage 5

    assert tracker.params == params
    path = straight_path(0.0, 0.0, 0.0, 40.0)
    return drive_line(tracker, path, Slot(x_m=45.0, y_m=0.0, heading_deg=0.0), n, spoil)[1]


@pytest.mark.parametrize("bad", ["measurement", "plan"])
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # the NaN fed in
def test_nan_faults_are_handled_like_rti(bad: str, params: VehicleParams,
                                         c_and_python: tuple[NmpcTracker, NmpcTracker]) -> None:
    c_steps, py_steps = (_line_steps(t, params, bad) for t in c_and_python)
    for c, py in zip(c_steps, py_steps, strict=True):
        assert (c.success, c.fallback) == (py.success, py.fallback)
        # A failed step's status may differ: the interpreted qrqp refuses NaN bounds before
        # solving, the generated one fails in the solve and the OSQP retry refuses them.
        assert c.status == py.status or not (c.success or py.success)
        np.testing.assert_array_equal(c.u, py.u)
        assert np.all(np.isfinite(c.u))
    assert c_steps[-1].success  # recovered at once
    if bad == "measurement":
        assert not c_steps[-2].success and c_steps[-2].fallback
