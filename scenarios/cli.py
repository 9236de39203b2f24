"""The ``semipark`` command line. Exit codes: 0 success, 1 a solve or run failed, 2 bad input."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from scenarios.io.outputs import check_writable_file, prepare_out_dir
from scenarios.spec.errors import InputError
from scenarios.spec.loader import DEFAULT_SCENARIO, bundled_names, load
from scenarios.spec.schema import Scenario
from tracker.compiler import CompileError, CompilerNotFoundError

if TYPE_CHECKING:
    from scenarios.jobs.pipeline import CaseOutcome


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as InputError (exit 2 with one message)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _add_scenario_arguments(parser: argparse.ArgumentParser, optional: bool = True) -> None:
    if optional:
        parser.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                            help=f"bundled name or YAML path (default: {DEFAULT_SCENARIO})")
    else:
        parser.add_argument("scenario", help="bundled name or YAML path")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a value, e.g. start.heading_deg=17")


def _cmd_apron(args: argparse.Namespace) -> int:
    from scenarios.commands import apron as apron_cmd

    return apron_cmd.run(args)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    for name in bundled_names():
        print(f"{name:24s} {load(name).description.splitlines()[0][:90]}")
    return 0


def _dump(scenario: Scenario) -> str:
    return yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False, allow_unicode=True,
                          width=100)


def _cmd_check(args: argparse.Namespace) -> int:
    from scenarios.spec.yard_build import build_yard, describe_yard

    scenario = load(args.scenario, args.overrides)
    print(f"# {args.scenario}: valid")
    print(_dump(scenario), end="")
    yard = build_yard(scenario)
    if yard is not None:  # as comments, so the output stays a loadable scenario
        print("# resolved " + "\n# ".join(describe_yard(scenario, yard)))
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from scenarios.jobs.open_loop import run_open_loop

    out = prepare_out_dir(args.out)
    scenario = load(args.scenario, args.overrides)
    summary = run_open_loop(scenario, out, seconds=args.seconds, steer_deg=args.steer_deg)
    print(summary)
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from scenarios.commands import plan as plan_cmd
    from scenarios.spec.convert import plan_settings, plan_task

    scenario = load(args.scenario, args.overrides)
    return plan_cmd.run(args, plan_task(scenario), plan_settings(scenario), scenario)


def _cmd_paper(args: argparse.Namespace) -> int:
    from scenarios.commands import paper as paper_cmd

    return paper_cmd.run(args)


def _print_plan(outcome: CaseOutcome) -> None:
    p = outcome.plan
    if not p.success:
        print(f"plan     {p.model}/{p.continuity}: {p.status} after {outcome.plan_time_s:.2f} s")
        return
    bound = (f" (Dubins bound {p.lower_bound_length_m:.2f} m, ratio {p.length_ratio:.4f})"
             if math.isfinite(p.lower_bound_length_m) else "")
    print(f"plan     {p.model}/{p.continuity}: {p.status}; length {p.length_m:.2f} m{bound}, "
          f"certified R_min {p.min_radius_m:.2f} m, {outcome.plan_time_s:.2f} s")
    if p.legs and math.isfinite(p.clearance_m):
        print(f"legs     {', '.join(f'{g.direction} {g.length_m:.2f} m' for g in p.legs)}; "
              f"certified clearance {p.clearance_m:.3f} m, max |hitch| {p.max_hitch_deg:.2f}°")


def _print_track(outcome: CaseOutcome) -> None:
    _print_plan(outcome)
    tr = outcome.tracking
    if tr is None:
        print(f"track    not run: {outcome.reason}")
        return
    m = tr.metrics
    print(f"forward  cross-track max {m.forward_max_cross_track_m:.3f} m, RMS "
          f"{m.forward_rms_cross_track_m:.3f} m; end {m.forward_end_position_error_m:.3f} m, "
          f"{m.forward_end_heading_error_deg:.2f}°")
    # the slot-wall envelope check applies where the truck reverses straight in (not to legs)
    walls = (f", wall clearance {m.min_wall_clearance_m:.2f} m" if "clearance" in tr.checks
             else "")
    print(f"reverse  trailer lateral {m.final_lateral_error_m:.3f} m, heading "
          f"{m.final_heading_error_deg:.2f}°, stop {m.final_stop_error_m:.3f} m; max |hitch| "
          f"{m.max_hitch_deg:.1f}°{walls}")
    if tr.clearance is not None:
        c = tr.clearance
        worst = min(c.by_obstacle_m, key=c.by_obstacle_m.__getitem__, default="-")
        room = (f"; straighten room {tr.straighten_room_m:.2f} m"
                if math.isfinite(tr.straighten_room_m) else "")
        print(f"yard     driven clearance {c.min_m:.3f} m (certified; least to {worst}), "
              f"contact {'yes' if c.contact else 'no'}{room}")
    print(f"nmpc     {len(tr.inputs)} steps, median {m.step_time_median_ms:.1f} ms, p99 "
          f"{m.step_time_p99_ms:.1f} ms, fallbacks {m.fallbacks}; {outcome.track_time_s:.1f} s")
    print(f"status   {tr.status}: {tr.reason}")


def _cmd_track(args: argparse.Namespace) -> int:
    from scenarios.jobs.pipeline import run_scenario
    from scenarios.plots import report

    out = prepare_out_dir(args.out)
    json_path = check_writable_file(args.json) if args.json else None
    scenario = load(args.scenario, args.overrides)
    outcome = run_scenario(scenario)
    _print_track(outcome)
    tracking = report.tracking_summary(outcome.tracking) if outcome.tracking else None
    plan_json = outcome.plan.to_json_dict()
    summary = (scenario, plan_json, tracking, outcome.status, outcome.parked)
    written = [report.write_summary(out / "summary.json", *summary)]
    if outcome.tracking is not None and outcome.path is not None:
        params = scenario.vehicle_params()
        written.append(report.write_trajectory(out, outcome.tracking))
        written += report.write_figures(out, scenario, params, outcome.path, outcome.tracking)
        if args.gif:
            written.append(report.write_gif(out, scenario, params, outcome.path,
                                            outcome.tracking))
    if json_path is not None:
        written.append(report.write_summary(json_path, *summary))
    print("wrote    " + ", ".join(str(w) for w in written))
    return 0 if outcome.parked else 1


def _cmd_study(args: argparse.Namespace) -> int:
    from scenarios.jobs import study
    from scenarios.jobs.pipeline import run_case
    from scenarios.plots import study as study_report

    if not args.vary:
        raise InputError("semipark study: give at least one --vary KEY=SPEC, "
                         "e.g. --vary start.heading_deg=0:30:4")
    if args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    variations = [study.parse_vary(spec) for spec in args.vary]
    cases = study.build_cases(args.scenario, tuple(args.overrides), variations)
    out = prepare_out_dir(args.out)
    try:
        records = study.run_study(args.scenario, cases, out, run_case, workers=args.workers,
                                  scheduler=args.scheduler, resume=args.resume)
    except study.StudyInterruptedError as exc:
        print(f"semipark: {exc}", file=sys.stderr)
        return 1
    keys = [v.key for v in variations]
    table = study_report.rows(records, keys)
    study_report.write_csv(out / "summary.csv", table)
    text = study_report.markdown(table, keys)
    (out / "summary.md").write_text(text, encoding="utf-8")
    for key in keys:
        study_report.plot_against(out, table, key)
    print(text, end="")
    print(f"wrote {out / study.RESULTS}, {out / 'summary.csv'}, {out / 'summary.md'} and plots")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="semipark", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("scenarios", help="list the bundled scenarios")
    p.set_defaults(func=_cmd_scenarios)

    p = sub.add_parser("check", help="validate a scenario and print it resolved")
    _add_scenario_arguments(p, optional=False)
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("simulate", help="drive an open-loop steering manoeuvre on the plant")
    _add_scenario_arguments(p)
    p.add_argument("--seconds", type=float, default=20.0, help="duration (default 20 s)")
    p.add_argument("--steer-deg", type=float, default=None,
                   help="steering angle held after the ramp (default: the planner's R_min)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output directory")
    p.set_defaults(func=_cmd_simulate)

    from scenarios.commands import paper as paper_cmd
    from scenarios.commands import plan as plan_cmd

    p = sub.add_parser("plan", help="plan the forward leg: optimal, certified control points")
    _add_scenario_arguments(p)
    plan_cmd.add_arguments(p)
    p.set_defaults(func=_cmd_plan)

    from scenarios.commands import apron as apron_cmd

    p = sub.add_parser("apron", help="the smallest apron depth at which the alley dock plans "
                                     "certified, beside the paper manoeuvre and the rule of "
                                     "thumb; exit 1 when none up to the limit works")
    _add_scenario_arguments(p)
    apron_cmd.add_arguments(p)
    p.set_defaults(func=_cmd_apron)

    p = sub.add_parser("paper", help="re-evaluate the paper's schemes beside its numbers")
    paper_cmd.add_arguments(p)
    p.set_defaults(func=_cmd_paper)

    p = sub.add_parser("track", help="plan, then park in closed loop (forward, straighten, "
                                     "reverse; the alley dock: the plan's legs); exit 0 when "
                                     "parked")
    _add_scenario_arguments(p)
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="also write summary.json to PATH")
    p.add_argument("--out", type=Path, default=Path("out"), help="output directory (default out)")
    p.add_argument("--gif", action="store_true", help="also write animation.gif")
    p.set_defaults(func=_cmd_track)

    p = sub.add_parser("study", help="plan and track the cross product of varied keys")
    _add_scenario_arguments(p)
    p.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                   help="SPEC a,b,c or start:stop:count; repeat for a cross product")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="run on a Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--resume", action="store_true", help="skip cases already in results.jsonl")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.set_defaults(func=_cmd_study)

    from scenarios.commands import export_tracker as export_cmd

    p = sub.add_parser("export-tracker", help="write the RTI tracker as C (sources, header, "
                                              "Makefile, a case runner and a recorded case)")
    _add_scenario_arguments(p)
    export_cmd.add_arguments(p)
    p.set_defaults(func=export_cmd.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit code instead of exiting (for tests and embedding)."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except (InputError, CompilerNotFoundError, CompileError) as exc:  # the C ones: 'rti-c'
        print(f"semipark: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semipark: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
