"""semipark: plan certified parking manoeuvres for a tractor-semitrailer and park it in closed loop.

Exit codes: 0 success, 1 a solve or run failed, 2 bad input. Each subcommand is a module of
:mod:`scenarios.commands` with ``add_arguments(parser)`` and ``run(args) -> int``; this module
only registers them. Only the module of the command being run is imported (``--help`` and a
mistyped command import them all, to describe every one); its heavy dependencies (solvers,
matplotlib, plotly) only when it runs.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence
from typing import TextIO

from scenarios.spec.errors import InputError
from scenarios.spec.sanity import ScenarioWarning
from tracker.compiler import CompileError, CompilerNotFoundError

COMMANDS: tuple[tuple[str, str, str], ...] = (
    ("scenarios", "list_scenarios", "list the bundled scenarios"),
    ("init", "init", "write a commented starting scenario (YAML) to edit"),
    ("check", "check", "validate a scenario and print it resolved (--brief: only what "
                       "differs from the defaults)"),
    ("simulate", "simulate", "drive an open-loop steering manoeuvre on the plant"),
    ("plan", "plan", "plan the manoeuvre (the paper's forward leg, or every leg of the alley "
                     "dock), certified; print it and write figures"),
    ("apron", "apron", "the smallest apron depth at which the alley dock plans certified, "
                       "beside the paper manoeuvre and the rule of thumb; exit 1 when none up "
                       "to the limit works"),
    ("paper", "paper", "re-evaluate the paper's schemes beside its numbers"),
    ("track", "track", "plan, then park in closed loop (forward, straighten, reverse; the "
                       "alley dock: the plan's legs); exit 0 when parked"),
    ("view", "view", "write the interactive HTML view of a semipark track result directory"),
    ("study", "study", "plan and track the cross product of varied keys"),
    ("export-tracker", "export_tracker", "write the RTI tracker as C (sources, header, "
                                         "Makefile, a case runner and a recorded case)"),
)
"""(subcommand, module in :mod:`scenarios.commands`, help), in the order ``--help`` lists."""


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as InputError (exit 2 with one message)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _description() -> str:
    """The module docstring's first line without its ``semipark:`` label, capitalised."""
    text = __doc__.split("\n", 1)[0].split(": ", 1)[1]
    return text[:1].upper() + text[1:]


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser with every subcommand of :data:`COMMANDS` registered.

    ``only``: the one subcommand whose arguments are added (its module alone is imported);
    the others are listed with their help but take no arguments. None: all of them.
    """
    parser = _Parser(prog="semipark", description=_description(),
                     epilog="Exit codes: 0 success, 1 a solve or run failed, 2 bad input. "
                            "'semipark COMMAND --help' describes a command.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, module_name, help_text in COMMANDS:
        p = sub.add_parser(name, help=help_text, description=help_text[:1].upper() + help_text[1:]
                           + ".")
        if only is None or name == only:
            module = importlib.import_module(f"scenarios.commands.{module_name}")
            module.add_arguments(p)
            p.set_defaults(func=module.run)
    return parser


def _command(argv: Sequence[str] | None) -> str | None:
    """The subcommand named first on the command line, when it is one of :data:`COMMANDS`."""
    words = list(sys.argv[1:] if argv is None else argv)
    names = {name for name, _, _ in COMMANDS}
    return words[0] if words and words[0] in names else None


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: TextIO | None = None, line: str | None = None) -> None:
    """A scenario warning as one line on stderr; any other warning as Python shows it."""
    if issubclass(category, ScenarioWarning):
        print(f"semipark: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit code instead of exiting (for tests and embedding)."""
    with warnings.catch_warnings():
        warnings.simplefilter("default", ScenarioWarning)  # each message once per run
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser(_command(argv)).parse_args(argv)
        return int(args.func(args))
    except (InputError, CompilerNotFoundError, CompileError) as exc:  # the C ones: 'rti-c'
        print(f"semipark: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semipark: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
