"""CasADi Functions evaluated in place on preallocated numpy arrays."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np


class Buffered:
    """A CasADi Function evaluated in place on numpy arrays (no DM conversions).

    ``inputs`` / ``outputs`` map the Function's argument / result names onto preallocated
    flat arrays; write the inputs, :meth:`__call__`, read (copy) the outputs.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        # (casadi's stub asks for a size too; the binding takes it from the buffer view)
        self._buf: Any
        self._buf, self._eval = fun.buffer()
        self.inputs = {fun.name_in(i): np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())}
        self.outputs = {fun.name_out(i): np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())}
        for i, arr in enumerate(self.inputs.values()):
            self._buf.set_arg(i, arr.data)
        for i, arr in enumerate(self.outputs.values()):
            self._buf.set_res(i, arr.data)

    def share_input(self, name: str, arr: np.ndarray) -> None:
        """Read input ``name`` from ``arr`` (e.g. another buffer's output): no copy."""
        i = list(self.inputs).index(name)
        if arr.shape != self.inputs[name].shape:
            raise ValueError(f"{name}: {arr.shape} for {self.inputs[name].shape}")
        self.inputs[name] = arr
        self._buf.set_arg(i, arr.data)

    def __call__(self) -> None:
        self._eval()

    def ret(self) -> int:
        """The Function's return code of the last call (0: success)."""
        return int(self._buf.ret())

    def stats(self) -> dict[str, Any]:
        """The Function's statistics of the last call."""
        stats: dict[str, Any] = self._buf.stats()
        return stats
