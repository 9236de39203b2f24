"""The system C compiler: ``$CC``, else the first of cc, gcc, clang on PATH.

Kept free of heavy imports so the command line can name a missing compiler cheaply.
"""

from __future__ import annotations

import os
import shlex
import shutil

COMPILERS = ("cc", "gcc", "clang")
"""Looked for on PATH, in this order, when ``CC`` is not set."""


class CompilerNotFoundError(RuntimeError):
    """No C compiler: neither ``CC`` nor any of :data:`COMPILERS` is on PATH."""


def find_compiler() -> list[str]:
    """The C compiler command: ``$CC`` (may carry flags), else the first of cc, gcc, clang.

    Raises
    ------
    CompilerNotFoundError
        Naming what was looked for.
    """
    cc = os.environ.get("CC", "").strip()
    if cc:
        cmd = shlex.split(cc)
        if shutil.which(cmd[0]) is None:
            raise CompilerNotFoundError(
                f"C compiler not found: CC={cc!r} is not on PATH; set CC to an installed "
                f"compiler or unset it to use one of {', '.join(COMPILERS)}")
        return cmd
    for name in COMPILERS:
        path = shutil.which(name)
        if path is not None:
            return [path]
    raise CompilerNotFoundError(
        f"no C compiler found: CC is not set and none of {', '.join(COMPILERS)} is on PATH; "
        f"install one (e.g. apt-get install gcc) or set CC (needed by tracker.solver 'rti-c')")


class CompileError(RuntimeError):
    """The C compiler failed, or the compiled library does not answer like its Functions."""
