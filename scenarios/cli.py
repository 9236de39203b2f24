"""The ``semipark`` command line. Exit codes: 0 success, 1 a solve or run failed, 2 bad input."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from scenarios.errors import InputError
from scenarios.loader import DEFAULT_SCENARIO, bundled_names, load
from scenarios.outputs import prepare_out_dir
from scenarios.schema import Scenario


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


def _cmd_scenarios(args: argparse.Namespace) -> int:
    for name in bundled_names():
        print(f"{name:24s} {load(name).description.splitlines()[0][:90]}")
    return 0


def _dump(scenario: Scenario) -> str:
    return yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False, allow_unicode=True,
                          width=100)


def _cmd_check(args: argparse.Namespace) -> int:
    scenario = load(args.scenario, args.overrides)
    print(f"# {args.scenario}: valid")
    print(_dump(scenario), end="")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from scenarios.open_loop import run_open_loop

    out = prepare_out_dir(args.out)
    scenario = load(args.scenario, args.overrides)
    summary = run_open_loop(scenario, out, seconds=args.seconds, steer_deg=args.steer_deg)
    print(summary)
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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit code instead of exiting (for tests and embedding)."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except InputError as exc:
        print(f"semipark: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semipark: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
