"""``semipark scenarios``: list the bundled scenarios with the first line of their description."""

from __future__ import annotations

import argparse

from scenarios.spec.loader import bundled_names, load

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No options."""


def run(args: argparse.Namespace) -> int:
    """Print one line per bundled scenario; exit code 0."""
    for name in bundled_names():
        print(f"{name:24s} {load(name).description.splitlines()[0][:90]}")
    return 0
