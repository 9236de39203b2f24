"""The ``rti-c`` backend: the RTI step, its Functions and its qrqp solves as compiled C.

The formulation, the warm start, the QP-step check and the fallback chain are those of
``rti`` (:mod:`tracker.nmpc`). One shared library holds CasADi's generated C for the step's
Functions and the hand-written step around them (``tracker/c/rti_step.c``, also what
``semipark export-tracker`` ships): the tracker calls the step's warm start and SQP iterations
through ctypes (:class:`CStep`), one call each per control step. A step that fails there is
redone by the Python chain on the compiled Functions, which adds the OSQP retry (the rare
path; CasADi generates no C for OSQP) and gives the same statuses as ``rti``. The generated
qrqp gets one edit, a memo that skips refactorising an unchanged KKT matrix
(:mod:`tracker.qrqp_memo`; same factors, same answers).
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from tracker.codegen import build
from tracker.qrqp_memo import patch

if TYPE_CHECKING:
    from tracker.nmpc import NmpcTracker

LIBRARY_NAME = "semipark_rti"
"""Stem of the generated C file and of the cached library."""
ROLES = ("qp_data", "qp", "qp_warm", "a_dw", "F")
"""The step's Functions, by role: QP data at the linearisation point, the cold and the
warm-started QP solve, A·Δw for the step check, and the prediction model."""
NOT_TRIED = -100
"""A QP attempt code of ``rti_iterate``: the attempt was not made."""

_QRQP_RETURN = {
    0: "success",
    1: "infeasible bounds",
    4: "Failed to calculate search direction",
    -1: "Maximum number of iterations reached",
}
"""Return codes of CasADi's generated qrqp, as the interpreted solver's status strings."""

_PTR = ctypes.c_void_p


def _address(arr: np.ndarray, size: int) -> int:
    """The data address of a float64, C-contiguous array of ``size`` values (the C side reads
    exactly that many: anything else is refused, never passed on)."""
    if arr.dtype != np.float64 or not arr.flags.c_contiguous or arr.size != size:
        raise ValueError(f"expected {size} contiguous float64 values, got {arr.dtype} "
                         f"{arr.shape}")
    address: int = arr.__array_interface__["data"][0]
    return address


class CStep:
    """The compiled step's warm start and SQP iterations, on preallocated buffers.

    Arguments travel as raw addresses (checked by :func:`_address`): ctypes' array
    conversions cost more than the warm start itself.

    Parameters
    ----------
    library
        The shared library holding ``rti_guess`` and ``rti_iterate``.
    nw, ng, n_params
        Sizes of the decision vector, of the constraints and of the parameter vector.
    """

    def __init__(self, library: Path, nw: int, ng: int, n_params: int) -> None:
        # PyDLL: the GIL stays held during a call, so two trackers in two threads never
        # share the step's static work space at once.
        lib = ctypes.PyDLL(str(library))
        self._guess = lib.rti_guess
        self._guess.restype = ctypes.c_int
        self._guess.argtypes = [_PTR] * 5
        self._iterate = lib.rti_iterate
        self._iterate.restype = ctypes.c_int
        self._iterate.argtypes = [_PTR] * 9
        self._nw, self._ng, self._np = nw, ng, n_params
        self.lam_x, self.lam_a = np.zeros(nw), np.zeros(ng)
        self._ints = np.zeros(4, dtype=np.intc)  # have_lam, iterations, codes[2]
        base = self._ints.__array_interface__["data"][0]
        size = self._ints.itemsize
        self._int_ptrs = (base, base + size, base + 2 * size)
        self._lam_ptrs = (_address(self.lam_x, nw), _address(self.lam_a, ng))

    def guess(self, w_prev: np.ndarray | None, p: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray) -> np.ndarray:
        """The warm start: ``w_prev`` shifted (None: cold), x_0 from ``p``, clipped."""
        nw = self._nw
        out = np.empty(nw)
        prev = None if w_prev is None else _address(w_prev, nw)
        self._guess(prev, _address(p, self._np), _address(lbx, nw), _address(ubx, nw),
                    _address(out, nw))
        return out

    def iterate(self, w: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                lam: tuple[np.ndarray, np.ndarray] | None,
                iterations: int) -> tuple[int, np.ndarray, int, tuple[int, int]]:
        """Up to ``iterations`` SQP iterations from ``w`` (copied); the return code, the
        iterate, the iterations done and the last QP's (warm, cold) attempt codes. On
        success :attr:`lam_x`, :attr:`lam_a` hold the last QP's multipliers."""
        nw, ints = self._nw, self._ints
        out = np.array(w, dtype=np.float64)
        if lam is not None:
            self.lam_x[:], self.lam_a[:] = lam
        ints[0], ints[1] = lam is not None, iterations
        flag = self._iterate(_address(out, nw), _address(p, self._np), _address(lbx, nw),
                             _address(ubx, nw), *self._lam_ptrs, *self._int_ptrs)
        return int(flag), out, int(ints[1]), (int(ints[2]), int(ints[3]))


def compiled(tracker: NmpcTracker,
             cache: Path | None = None) -> tuple[dict[str, ca.Function], Path, CStep]:
    """The compiled step of ``tracker`` (its ``rti_functions``, one per role of
    :data:`ROLES`): the Functions by role, the library, and the step's entry points.

    Parameters
    ----------
    tracker
        An 'rti' / 'rti-c' tracker whose formulation is built.
    cache
        The cache directory (default :func:`tracker.codegen.cache_dir`).
    """
    from tracker.rti_export import C_DIR, data_text, header_text

    functions = tracker.rti_functions
    missing = set(ROLES) - set(functions)
    if missing:
        raise ValueError(f"missing RTI functions: {', '.join(sorted(missing))}")
    ordered = [functions[role] for role in ROLES]
    names = [f.name() for f in ordered]
    if len(set(names)) != len(names):
        raise ValueError(f"RTI functions need distinct names, got {names}")
    extra = {"rti_step.h": header_text(tracker), "rti_data.c": data_text(tracker),
             "rti_step.c": (C_DIR / "rti_step.c").read_text(encoding="utf-8")}
    loaded, library = build(ordered, LIBRARY_NAME, cache, extra, source_transform(tracker))
    step = CStep(library, tracker._nw, tracker._lbg.size, tracker._np)
    return ({role: loaded[f.name()] for role, f in zip(ROLES, ordered, strict=True)}, library,
            step)


def source_transform(tracker: NmpcTracker) -> Callable[[str], str]:
    """The edit of the step's generated C: qrqp's KKT memo (:mod:`tracker.qrqp_memo`)."""
    nz = tracker._nw + tracker._lbg.size

    def transform(source: str) -> str:
        return patch(source, nz)[0]

    return transform


def qp_outcome(code: int) -> tuple[bool, str]:
    """Success and status string of a compiled qrqp call from its return code."""
    return code == 0, _QRQP_RETURN.get(code, f"failed (return code {code})")


def solved_status(codes: tuple[int, int]) -> str | None:
    """The 'rti' status of a step solved in C from its last QP's (warm, cold) attempt codes;
    None when the Python chain must give it (a QP step rejected by the check: its status
    names the violation)."""
    warm, cold = codes
    if warm == 0:
        return "qrqp: success"
    if cold == 0 and warm in _QRQP_RETURN:
        return f"qrqp: {_QRQP_RETURN[warm]}; qrqp cold: success"
    return None
