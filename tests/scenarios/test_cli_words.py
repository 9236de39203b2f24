"""What the command line says: plain words for the plan and the clearance, help that is up to
date, descriptions not cut mid-word, a short template (check --brief, init), warnings on
values that are probably mistakes, and progress on stderr only."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import pytest

import scenarios.commands.apron as apron_cmd
from planner import PlanResult
from scenarios import load
from scenarios.cli import main
from scenarios.io.plan_words import VIOLATION_FLOOR, plain_summary, violated
from scenarios.io.progress import Progress
from scenarios.jobs.study import build_cases, parse_vary, run_study
from scenarios.spec.loader import bundled_names
from scenarios.spec.sanity import ScenarioWarning


def _line(out: str, label: str) -> str:
    """A report line by its label, with its wrapped continuation lines joined."""
    lines = out.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(f"{label:<9s}"))
    rest = [line.strip() for line in lines[i + 1:]]
    more = []
    for line, raw in zip(rest, lines[i + 1:], strict=True):
        if not raw.startswith(" " * 9):
            break
        more.append(line)
    return " ".join([lines[i][9:].strip(), *more])


# ----------------------------------------------------------------------------- track and plan


def test_track_says_what_the_driven_clearance_is_measured_against(
        alley_tracked: tuple[int, Path, str]) -> None:
    code, out, stdout = alley_tracked
    assert code == 0
    yard = _line(stdout, "yard")
    tracking = json.loads((out / "summary.json").read_text())["tracking"]
    assert yard.startswith(f"driven clearance {tracking['min_clearance_m']:.3f} m (yard asks "
                           f"0.30 m")
    assert "least to stall-" in yard and "certified between samples" in yard
    assert "contact no" in yard


def test_the_plan_is_said_in_plain_words_and_the_certificate_kept_in_the_json(
        alley_tracked: tuple[int, Path, str]) -> None:
    _, out, stdout = alley_tracked
    plan = json.loads((out / "summary.json").read_text())["plan"]
    words = _plan_words(stdout)
    legs = plan["legs"]
    total = sum(leg["length_m"] for leg in legs)
    for needle in ("2 leg(s), 1 cusp", f"forward {legs[0]['length_m']:.2f} m",
                   f"reverse {legs[1]['length_m']:.2f} m", f"{total:.2f} m driven in all",
                   f"keeps at least {plan['clearance_m']:.3f} m from every obstacle "
                   f"(yard asks 0.3 m)", f"hitch within {plan['max_hitch_deg']:.1f}° (limit 60°)"):
        assert needle in words, needle
    for jargon in ("quintic", "dκ/ds", "G2", "at-rest"):
        assert jargon not in stdout
    # the JSON adds both, renames nothing: reason keeps the planner's text
    assert plan["summary"] == words and plan["certificate"] == plan["reason"]
    assert "certified G2 quintic chains" in plan["certificate"]


def _plan_words(stdout: str) -> str:
    lines = stdout.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("plan     "))
    words = []
    for line in lines[i + 1:]:
        if not line.startswith(" " * 9):
            break
        words.append(line.strip())
    return " ".join(words)


def test_the_paper_plan_names_each_length() -> None:
    result = _plan_result(success=True, reason="technical", length_m=50.12,
                          lower_bound_length_m=49.10)
    words = plain_summary(result)
    assert words.startswith("path to the goal 50.12 m (2.1 % above the shortest possible, "
                            "49.10 m)")
    assert "turns no tighter than 15.00 m radius" in words
    failed = _plan_result(success=False, reason="IPOPT converged but ...")
    assert plain_summary(failed) == "IPOPT converged but ..."


def _plan_result(success: bool, reason: str, violations: dict[str, float] | None = None,
                 length_m: float = 50.0, lower_bound_length_m: float = math.nan) -> PlanResult:
    return PlanResult(success=success, status="solved" if success else "verification_failed",
                      return_status="Solve_Succeeded", reason=reason, model="hybrid",
                      continuity="g2", iterations=1, solve_time_s=0.1, curve=None,
                      length_m=length_m, min_radius_m=15.0012, start_heading_deg=0.0,
                      end_heading_deg=90.0, lower_bound_length_m=lower_bound_length_m,
                      length_ratio=math.nan, max_sharpness_per_m2=0.04,
                      violations=violations or {})


def test_violations_are_listed_only_when_they_violate() -> None:
    rounding = {"g1_joints": 6e-15, "g2_joints": 2.7e-14, "end_position": 0.0}
    named = _plan_result(False, "IPOPT converged but the independent check failed: "
                                "curvature (0.25).", {**rounding, "curvature": 0.25})
    assert violated(named) == {"curvature": 0.25}
    unnamed = _plan_result(False, "the solver gave up", {**rounding, "sharpness": 3e-3})
    assert violated(unnamed) == {"sharpness": 3e-3}
    assert violated(_plan_result(False, "x", rounding)) == {}
    assert VIOLATION_FLOOR > max(rounding.values())
    assert violated(_plan_result(True, "fine", {"cusp_steering": 0.13})) == {}


# ----------------------------------------------------------------------------- help


def _help(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 0
    return capsys.readouterr().out


def test_help_is_up_to_date(capsys: pytest.CaptureFixture[str]) -> None:
    top = _help(["--help"], capsys)
    assert "``" not in top and "command line." not in top
    assert "tractor-semitrailer" in top and "Exit codes" in top
    for name in ("init", "view"):
        assert re.search(rf"^\s+{name}\s", top, re.MULTILINE), name
    plan = _help(["plan", "--help"], capsys)
    assert "plan the forward leg" not in plan and "alley" in plan
    track = _help(["track", "--help"], capsys)
    assert "--html" in track and "--progress" in track
    assert "--brief" in _help(["check", "--help"], capsys)


def test_scenarios_are_listed_without_cutting_a_word(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == bundled_names()
    for line in lines:
        name, shown = line.split(maxsplit=1)
        full = " ".join(load(name).description.split())
        if shown.endswith(" …"):
            kept = shown[:-2]
            assert full.startswith(kept) and full[len(kept)] == " ", line
        else:
            assert shown == full, line


# ----------------------------------------------------------------------------- templates


@pytest.mark.parametrize("name", ["dock-alley", "paper-yard", "paper-mismatch-noise"])
def test_check_brief_prints_only_what_differs_and_loads_as_the_same_scenario(
        name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", name, "--brief"]) == 0
    out = capsys.readouterr().out
    assert main(["check", name]) == 0
    full = capsys.readouterr().out
    assert len(out.splitlines()) < len(full.splitlines()) / 3
    assert "weights:" not in out and "Q_p" not in out  # the tracker weights are defaults
    copy = tmp_path / "copy.yaml"
    copy.write_text(out, encoding="utf-8")
    assert load(copy) == load(name)


def test_check_brief_with_overrides_keeps_them(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "dock-alley", "--brief", "--set", "tracker.horizon=40",
                 "--set", "vehicle.trailer.length_m=14.0"]) == 0
    out = capsys.readouterr().out
    assert "horizon: 40" in out and "length_m: 14.0" in out and "dt_s" not in out
    copy = tmp_path / "copy.yaml"
    copy.write_text(out, encoding="utf-8")
    assert load(copy) == load("dock-alley", ["tracker.horizon=40",
                                            "vehicle.trailer.length_m=14.0"])


@pytest.mark.parametrize("source", [None, "paper-yard"])
def test_init_writes_a_commented_scenario_that_loads(
        source: str | None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "my-yard.yaml"
    argv = ["init", str(target)] + (["--from", source] if source else [])
    assert main(argv) == 0
    assert str(target) in capsys.readouterr().out
    text = target.read_text(encoding="utf-8")
    assert text.startswith("# A semipark scenario, started from")
    assert "# Tractor heading, counter-clockwise from +x." in text
    assert "degrees" in text
    written = load(target)
    assert written.name == "my-yard"
    assert written.model_copy(update={"name": "x"}) == load(source or "dock-alley").model_copy(
        update={"name": "x"})
    assert main(["check", str(target)]) == 0
    # the rig's dimensions are there to uncomment: uncommented they load as the defaults
    assert "# vehicle:\n#   tractor_wheelbase_m: 3.8" in text
    uncommented = tmp_path / "uncommented.yaml"
    uncommented.write_text(text.replace("# vehicle:", "vehicle:").replace("#   ", "  "),
                           encoding="utf-8")
    assert load(uncommented) == written


def test_init_does_not_overwrite_without_force(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "mine.yaml"
    target.write_text("keep me", encoding="utf-8")
    assert main(["init", str(target)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert target.read_text() == "keep me"
    assert main(["init", str(target), "--force"]) == 0 and load(target).name == "mine"


# ----------------------------------------------------------------------------- input sanity


def _check_err(capsys: pytest.CaptureFixture[str], *sets: str, code: int = 0) -> str:
    argv = ["check", "dock-alley", "--brief"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return captured.err


def test_an_angle_that_looks_like_radians_is_warned_of(capsys: pytest.CaptureFixture[str]) -> None:
    err = _check_err(capsys, "start.heading_deg=3.1416")
    assert err == ("semipark: warning: dock-alley (bundled): start.heading_deg: 3.1416 looks "
                   "like radians (3.1416 rad = 180.00°); angles are in degrees: write 180 if "
                   "that is what you meant\n")
    assert main(["check", "paper-perpendicular", "--set", "goal.heading_deg=1.5708"]) == 0
    assert "goal.heading_deg: 1.5708 looks like radians" in capsys.readouterr().err
    assert "vehicle.max_hitch_deg: 0.9 looks like radians (0.9 rad = 51.57°)" in _check_err(
        capsys, "vehicle.max_hitch_deg=0.9")
    # plausible degrees stay silent: whole numbers, and small angles that are no round
    # fraction of π once read as radians
    for value in ("17", "2.5", "-0.25", "180", "0"):
        assert _check_err(capsys, f"start.heading_deg={value}") == "", value


def test_load_issues_the_warning_as_a_scenario_warning() -> None:
    with pytest.warns(ScenarioWarning, match=r"start\.hitch_deg: 0\.5236 .*30\.00°"):
        load("dock-alley", ["start.hitch_deg=0.5236"])


def test_a_start_inside_a_parked_trailer_is_reported_on_start(
        capsys: pytest.CaptureFixture[str]) -> None:
    # stall+1 is centred at x = -3.6, its trailer from y = -16 to -2.4; reversing the rig
    # into it puts the tractor on that trailer
    err = _check_err(capsys, "start.x_m=-3.6", "start.y_m=-6", "start.heading_deg=90",
                     code=2)
    assert err.startswith("semipark: error: dock-alley (bundled): start: obstacle 'stall+1' "
                          "(yard.stalls.occupied) overlaps the start pose's")
    assert "yard.apron_depth_m:" not in err and "allowed: a start pose" in err
    wall = _check_err(capsys, "start.y_m=35", code=2)
    assert "start: the boundary (the apron's edge, yard.apron_depth_m = 36" in wall


def test_an_obstacle_outside_the_drivable_area_is_warned_of(
        capsys: pytest.CaptureFixture[str]) -> None:
    outside = "{name: kiosk, box: {x_m: 100, y_m: 10, length_m: 2, width_m: 2}}"
    inside = "{name: post, box: {x_m: 20, y_m: 30, length_m: 1, width_m: 1}}"
    err = _check_err(capsys, f"yard.obstacles=[{inside}, {outside}]")
    assert err == ("semipark: warning: dock-alley (bundled): yard.obstacles[1]: obstacle "
                   "'kiosk' lies wholly outside the drivable area (the apron or boundary, and "
                   "the slot), so nothing can hit it; check its coordinates\n")
    assert _check_err(capsys, f"yard.obstacles=[{inside}]") == ""


# ----------------------------------------------------------------------------- progress


def test_progress_lines_go_to_stderr_only_when_asked_or_on_a_terminal(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    Progress().step("silent")  # pytest's stderr is not a terminal
    assert capsys.readouterr() == ("", "")
    Progress(forced=True).step("asked")
    out, err = capsys.readouterr()
    assert out == "" and re.fullmatch(r"semipark: asked \(\d+\.\d s\)\n", err)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    Progress().step("terminal")
    assert capsys.readouterr().err.startswith("semipark: terminal")


def test_apron_prints_a_progress_line_per_probe(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    import scenarios.plots.plan

    scenario = load("dock-alley")

    def probe(source, overrides, depth, manoeuvre, held=None):  # a stand-in: docks from 30 m
        ok = depth >= 30.0
        return apron_cmd.Probe(depth, "solved" if ok else "infeasible", 80.0 if ok else None,
                               2 if ok else 0, result=object() if ok else None,  # type: ignore
                               scenario=scenario if ok else None, reason="stand-in")

    monkeypatch.setattr(apron_cmd, "probe_depth", probe)
    monkeypatch.setattr(apron_cmd, "paper_depth_m", lambda *a: (None, probe("", (), 1.0, "")))
    monkeypatch.setattr(scenarios.plots.plan, "write_plan_figures", lambda *a: [])
    argv = ["apron", "dock-alley", "--limit-m", "40", "--low-m", "20", "--out", str(tmp_path)]
    assert main(argv) == 0
    quiet = capsys.readouterr()
    assert main([*argv, "--progress"]) == 0
    loud = capsys.readouterr()
    assert quiet.err == "" and "minimum apron  30." in loud.out
    steps = [line for line in loud.err.splitlines() if line.startswith("semipark: apron:")]
    probes = [line for line in loud.out.splitlines() if line.startswith("  apron ")]
    assert len(steps) == len(probes) + 1 >= 6  # each probe, then the paper manoeuvre
    assert "semipark:" not in loud.out
    assert _mask(loud.out) == _mask(quiet.out)  # stdout is unchanged by --progress


def _mask(text: str) -> str:
    return re.sub(r"\d+(\.\d+)?", "#", text)


def test_study_prints_a_line_per_case_when_asked(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from tests.scenarios.study_cases import geometry_case

    cases = build_cases("paper-perpendicular", (), [parse_vary("start.heading_deg=0,10")])
    for name, forced in (("quiet", False), ("loud", True)):
        (tmp_path / name).mkdir()
        run_study("paper-perpendicular", cases, tmp_path / name, geometry_case,
                  show_progress=forced)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 2 and all(line.startswith("semipark: study: case ") for line in lines)
    assert "case 2 of 2 done" in lines[1]


def test_the_planner_reports_each_leg_count_it_tries(capsys: pytest.CaptureFixture[str],
                                                     tmp_path: Path) -> None:
    argv = ["plan", "dock-alley", "--out", str(tmp_path), "--progress"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "semipark: alley dock: trying 2 legs (of at most 4)" in err
    assert "semipark:" not in out and "solved:" in out  # the table and words stay on stdout
