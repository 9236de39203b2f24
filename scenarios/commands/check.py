"""``semipark check``: validate a scenario and print it fully resolved (a loadable YAML)."""

from __future__ import annotations

import argparse

import yaml

from scenarios.commands.arguments import add_scenario_arguments
from scenarios.spec.loader import load
from scenarios.spec.schema import Scenario

__all__ = ["add_arguments", "dump", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario (required) and ``--set``."""
    add_scenario_arguments(parser, optional=False)


def dump(scenario: Scenario) -> str:
    """``scenario`` as YAML with every key, in schema order."""
    return yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False, allow_unicode=True,
                          width=100)


def run(args: argparse.Namespace) -> int:
    """Print the resolved scenario, then its yard's obstacles as comments; exit code 0."""
    from scenarios.spec.yard_build import build_yard, describe_yard

    scenario = load(args.scenario, args.overrides)
    print(f"# {args.scenario}: valid")
    print(dump(scenario), end="")
    yard = build_yard(scenario)
    if yard is not None:  # as comments, so the output stays a loadable scenario
        print("# resolved " + "\n# ".join(describe_yard(scenario, yard)))
    return 0
