"""``semipark export-tracker``: the scenario's RTI tracker as a stand-alone C package.

Writes the generated C, the step's header, a Makefile, the case runner and ``case.csv``: the
scenario planned and tracked in closed loop with the RTI tracker (the formulation the C
reproduces), every step's parameters and applied input recorded, so the runner can replay
it without Python and compare its inputs with the recorded ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

from scenarios.commands.arguments import add_scenario_arguments
from scenarios.io.outputs import prepare_out_dir
from scenarios.jobs.pipeline import plan_scenario, sampled_path, slot_of
from scenarios.spec.convert import plant, tracker_settings
from scenarios.spec.errors import InputError
from scenarios.spec.loader import load

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the scenario, ``--set``, ``--out DIR`` and ``--seconds S``."""
    add_scenario_arguments(parser)
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="directory for the C package")
    parser.add_argument("--seconds", type=float, default=None, metavar="S",
                        help="record only the first S seconds of the closed loop "
                             "(default: the whole manoeuvre)")


def run(args: argparse.Namespace) -> int:
    """Plan, track with recording, write the package; 0 on success, 1 if planning failed."""
    from tracker.closed_loop import run as run_loop
    from tracker.nmpc import NmpcTracker
    from tracker.reference import Reference
    from tracker.rti_export import record_case, write_case_csv, write_package

    if args.seconds is not None and not (math.isfinite(args.seconds) and args.seconds > 0):
        raise InputError(f"--seconds must be a finite number > 0, got {args.seconds!r}")
    out = prepare_out_dir(args.out)
    scenario = load(args.scenario, args.overrides)
    settings = tracker_settings(scenario)
    if settings.qp_solver != "qrqp":
        raise InputError(f"{args.scenario}: tracker.qp_solver: {settings.qp_solver!r} has no "
                         f"C code; allowed for export-tracker: 'qrqp'")
    # The C package is the RTI step; 'rti' gives the same inputs as 'rti-c' without
    # compiling here.
    changes: dict[str, object] = {"solver": "rti"}
    if args.seconds is not None:
        changes["max_time_s"] = args.seconds
    settings = dataclasses.replace(settings, **changes)  # type: ignore[arg-type]
    result = plan_scenario(scenario)
    if not result.success:
        print(f"plan     {result.status}: {result.reason}; nothing to record")
        return 1
    params = scenario.vehicle_params()
    tracker = NmpcTracker(params, settings)
    reference = Reference(sampled_path(result), slot_of(scenario), params, settings)
    with record_case(tracker) as rows:
        tracking = run_loop(reference, tracker, plant(scenario), envelope=False)
    written = write_package(tracker, out)
    written.append(write_case_csv(rows, out / "case.csv", tracker.formulation.n_params))
    print(f"recorded {len(rows)} steps ({tracking.status}: {tracking.reason})")
    print("wrote    " + ", ".join(str(w) for w in written))
    print(f"build    make -C {out} && {out / 'run_case'} {out / 'case.csv'}")
    return 0
