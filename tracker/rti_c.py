"""The ``rti-c`` backend: the RTI step's Functions and its qrqp QP solves as compiled C.

The formulation, the warm start, the QP-step check and the fallback chain stay those of
``rti`` (:mod:`tracker.nmpc`); only the Functions it evaluates are replaced by their
CasADi-generated, compiled counterparts (:mod:`tracker.codegen`). The OSQP retry stays
interpreted: it is the rare path, and CasADi generates no C for OSQP.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import casadi as ca

from tracker.codegen import build

LIBRARY_NAME = "semipark_rti"
"""Stem of the generated C file and of the cached library."""
ROLES = ("qp_data", "qp", "qp_warm", "a_dw", "F")
"""The step's Functions, by role: QP data at the linearisation point, the cold and the
warm-started QP solve, A·Δw for the step check, and the prediction model."""

_QRQP_RETURN = {
    0: "success",
    1: "infeasible bounds",
    4: "Failed to calculate search direction",
    -1: "Maximum number of iterations reached",
}
"""Return codes of CasADi's generated qrqp, as the interpreted solver's status strings."""


def compiled(functions: Mapping[str, ca.Function],
             cache: Path | None = None) -> tuple[dict[str, ca.Function], Path]:
    """The compiled counterparts of the RTI step's Functions, keyed by role, and the library.

    Parameters
    ----------
    functions
        One CasADi Function per role of :data:`ROLES`.
    cache
        The cache directory (default :func:`tracker.codegen.cache_dir`).
    """
    missing = set(ROLES) - set(functions)
    if missing:
        raise ValueError(f"missing RTI functions: {', '.join(sorted(missing))}")
    ordered = [functions[role] for role in ROLES]
    names = [f.name() for f in ordered]
    if len(set(names)) != len(names):
        raise ValueError(f"RTI functions need distinct names, got {names}")
    loaded, library = build(ordered, LIBRARY_NAME, cache)
    return {role: loaded[f.name()] for role, f in zip(ROLES, ordered, strict=True)}, library


def qp_outcome(code: int) -> tuple[bool, str]:
    """Success and status string of a compiled qrqp call from its return code."""
    return code == 0, _QRQP_RETURN.get(code, f"failed (return code {code})")
