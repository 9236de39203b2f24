"""Execute the notebooks headless, top to bottom, the way CI does.

Each ``notebooks/NN_*.py`` (jupytext ``py:percent``) is converted to an ``.ipynb`` in a
temporary directory with jupytext's Python API and executed there with nbclient on the
``python3`` kernel of the interpreter running this script (run it with the venv's python).
Nothing is written into the repository; the kernel's working directory is the temporary one.

The notebooks run in their fast mode (the environment variable ``CI=1``: small sweeps)
unless ``--full`` is given. A failing cell stops that notebook with a message naming the
notebook, the cell and its first line in the ``.py`` file; the other notebooks still run, and
the exit code is 1 if any failed (2 for bad usage).

    python notebooks/run_notebooks.py                 # all notebooks, fast mode
    python notebooks/run_notebooks.py notebooks/02_planner_weights.py --full
    python notebooks/run_notebooks.py --executed-dir DIR   # keep the executed .ipynb
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
KERNEL = "python3"


def default_notebooks() -> list[Path]:
    """The notebooks in this folder, in their numbered order."""
    return sorted(HERE.glob("[0-9][0-9]_*.py"))


@dataclass(frozen=True)
class Outcome:
    """One notebook's execution: ok, or the cell that failed and why."""

    path: Path
    ok: bool
    seconds: float
    message: str = ""


def _first_line(text: str, source: str) -> int | None:
    """1-based line of the .py file where a cell's source starts (None if not found)."""
    lines = [ln for ln in source.splitlines() if ln.strip()]
    if not lines:
        return None
    at = text.find(lines[0])
    return None if at < 0 else text.count("\n", 0, at) + 1


def _display(path: Path) -> str:
    """``path`` relative to the working directory where possible (how the user named it)."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _plain(text: str) -> str:
    """Text without the terminal colour codes of IPython tracebacks."""
    return re.sub(r"\x1b\[[0-9;]*m", "", text)


def _short_error(exc: BaseException) -> str:
    """The error's last lines: the exception name and message, not the whole traceback."""
    ename = getattr(exc, "ename", type(exc).__name__)
    evalue = getattr(exc, "evalue", str(exc))
    return _plain(f"{ename}: {evalue}".strip())


def execute(path: Path, timeout_s: float, executed_dir: Path | None = None) -> Outcome:
    """Convert ``path`` and run every code cell; stop at the first failing cell."""
    import jupytext
    import nbformat
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    t0 = time.perf_counter()
    text = path.read_text(encoding="utf-8")
    try:
        nb = jupytext.reads(text, fmt="py:percent")
    except Exception as exc:  # a notebook that does not even parse
        return Outcome(path, False, 0.0, f"{_display(path)}: jupytext cannot read it: {exc}")
    nb.metadata["kernelspec"] = {"name": KERNEL, "display_name": "Python 3", "language": "python"}
    with tempfile.TemporaryDirectory(prefix="semipark-nb-") as tmp:
        ipynb = Path(tmp) / f"{path.stem}.ipynb"
        nbformat.write(nb, ipynb)
        nb = nbformat.read(ipynb, as_version=4)
        # IPC sockets in the temporary folder: local only, no TCP ports
        km = KernelManager(kernel_name=KERNEL, transport="ipc", ip=str(Path(tmp) / "kernel"))
        client = NotebookClient(nb, km=km, timeout=int(timeout_s), kernel_name=KERNEL,
                                resources={"metadata": {"path": tmp}}, allow_errors=False)
        failure = ""
        with client.setup_kernel(cleanup_kc=True):  # shut the kernel down after
            for index, cell in enumerate(nb.cells):
                if cell.cell_type != "code":
                    continue
                try:
                    client.execute_cell(cell, index)
                except (CellExecutionError, CellTimeoutError, DeadKernelError) as exc:
                    line = _first_line(text, cell.source)
                    where = f"cell {index + 1} of {len(nb.cells)}" + (
                        f" (line {line})" if line else "")
                    kind = {CellTimeoutError: f"timed out after {timeout_s:g} s",
                            DeadKernelError: "the kernel died"}.get(type(exc), "raised")
                    failure = (f"{_display(path)}: {where} {kind}: {_short_error(exc)}\n"
                               f"{_plain(str(exc)).strip()}\n")
                    break
        if executed_dir is not None:
            executed_dir.mkdir(parents=True, exist_ok=True)
            nbformat.write(nb, executed_dir / ipynb.name)
    return Outcome(path, not failure, time.perf_counter() - t0, failure)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="*", type=Path,
                        help="notebook .py files (default: every notebooks/NN_*.py)")
    parser.add_argument("--full", action="store_true",
                        help="full-size sweeps (default: fast mode, CI=1)")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds allowed per cell (default 600)")
    parser.add_argument("--executed-dir", type=Path, default=None,
                        help="also write the executed .ipynb files (with outputs) here")
    args = parser.parse_args(argv)
    paths = [p.resolve() for p in args.notebooks] or default_notebooks()
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        parser.error(f"no such notebook: {', '.join(missing)}")
    if not paths:
        parser.error(f"no notebooks found in {HERE}")
    # The kernel inherits this environment: fast mode and a non-interactive backend.
    if args.full:
        os.environ.pop("CI", None)
    else:
        os.environ["CI"] = "1"
    os.environ.setdefault("MPLBACKEND", "Agg")
    mode = "full" if args.full else "fast (CI=1)"
    print(f"executing {len(paths)} notebook(s), {mode}, kernel {KERNEL} of {sys.executable}",
          flush=True)
    outcomes = []
    total = time.perf_counter()
    for path in paths:
        outcome = execute(path, args.timeout, args.executed_dir)
        outcomes.append(outcome)
        verdict = "ok  " if outcome.ok else "FAIL"
        print(f"{verdict} {path.name:32s} {outcome.seconds:7.1f} s", flush=True)
        if not outcome.ok:
            print(outcome.message, file=sys.stderr, flush=True)
    failed = [o for o in outcomes if not o.ok]
    print(f"{len(outcomes) - len(failed)} of {len(outcomes)} notebook(s) ran, "
          f"{time.perf_counter() - total:.1f} s in all", flush=True)
    if failed:
        names = ", ".join(o.path.name for o in failed)
        print(f"notebooks failed: {names}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
