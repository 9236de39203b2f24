"""The separating lines the NMPC keeps its bodies behind, chosen per step from the predicted motion.

For every stage k = 1..N of the horizon, each body (tractor, trailer) and the ``pieces``
nearest convex pieces of the yard (obstacles and the drivable area's outside,
:func:`vehicle.separation.yard_pieces`), the line is the best separating axis between the
body placed on the *predicted* pose and the piece (:func:`vehicle.separation.separating_lines`;
pieces ranked by :func:`vehicle.separation.nearest`). The predicted poses are the previous
solution's states shifted one step (where the truck will go, which a trailer longer than the
model's can take far off the reference); without one (the first step of a phase) the
reference's poses. The formulation then asks every corner
p of the body's predicted rectangle to keep ``n·p ≥ support + keep`` (linear in the corners,
softened by a slack, :mod:`tracker.formulation`). A line is packed as (n_x, n_y, offset) with
offset = support + keep; an unused slot (no yard, fewer pieces than slots) is (0, 0, -1),
which every state satisfies.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from tracker.samples import RefWindow
from vehicle.geometry import tractor_corners, trailer_corners
from vehicle.params import VehicleParams
from vehicle.separation import YardPieces, nearest, separating_lines, yard_pieces
from vehicle.yard import Yard

__all__ = ["BODIES", "INACTIVE_LINE", "KeepClear"]

BODIES = ("tractor", "trailer")
"""The bodies whose corners the lines constrain, in the parameter layout's order."""
INACTIVE_LINE = (0.0, 0.0, -1.0)
"""(n_x, n_y, offset) of an unused line slot: 0·p − (−1) = 1 > 0 holds for every state."""


class KeepClear:
    """Per-step separating lines for one yard.

    Parameters
    ----------
    params
        The controller's vehicle (body outlines).
    yard
        Obstacles and boundary; None or empty: every slot inactive.
    pieces
        Lines per stage and body (the nearest pieces).
    keep_m
        Distance each corner keeps from its line's piece [m].
    """

    def __init__(self, params: VehicleParams, yard: Yard | None, pieces: int,
                 keep_m: float) -> None:
        self.params, self.n_pieces, self.keep_m = params, int(pieces), float(keep_m)
        self.pieces: YardPieces | None = (yard_pieces(yard) if yard is not None
                                          and not yard.is_empty else None)
        if self.pieces is not None and self.pieces.size == 0:
            self.pieces = None
        self.chosen: np.ndarray = np.zeros((0, len(BODIES), 0), dtype=int)
        """The last :meth:`lines` call's piece indices (N, 2, pieces) (diagnostics)."""

    def lines(self, ref: RefWindow, lengths: Any,
              predicted: np.ndarray | None = None) -> np.ndarray:
        """Lines (N, 2, pieces, 3) for stages 1..N, bodies placed with the model's
        ``lengths`` (L0, a, L1) on the ``predicted`` states (N+1, 5), or, when None, on the
        poses of ``ref``."""
        n = ref.tractor.shape[0] - 1
        out = np.empty((n, len(BODIES), self.n_pieces, 3))
        out[:] = INACTIVE_LINE
        if self.pieces is None or self.n_pieces == 0:
            return out
        states = self.reference_states(ref) if predicted is None else predicted
        if states.shape != (n + 1, 5):
            raise ValueError(f"predicted states must be ({n + 1}, 5), got {states.shape}")
        corners = self.corners(states, lengths)[1:]
        sep = separating_lines(corners, self.pieces.polygons)
        pick = nearest(sep.gap, self.n_pieces)  # (N, 2, m), m <= pieces
        self.chosen = pick
        m = pick.shape[-1]
        normal = np.take_along_axis(sep.normal, pick[..., None], axis=2)
        support = np.take_along_axis(sep.support, pick, axis=2)
        out[:, :, :m, :2] = normal
        out[:, :, :m, 2] = support + self.keep_m
        return out

    @staticmethod
    def reference_states(ref: RefWindow) -> np.ndarray:
        """States (N+1, 5) on the reference's poses (tractor pose, trailer heading)."""
        return np.column_stack([ref.tractor, ref.trailer[:, 2], np.zeros(len(ref.tractor))])

    def corners(self, states: np.ndarray, lengths: Any) -> np.ndarray:
        """Corners (K, 2, 4, 2) of both bodies at ``states`` (K, 5)."""
        L0, a, L1 = (float(v) for v in np.asarray(lengths, dtype=float).reshape(3))
        model = replace(self.params, tractor_wheelbase_m=L0, coupling_offset_m=a,
                        trailer_wheelbase_m=L1)
        return np.stack([tractor_corners(states, model), trailer_corners(states, model)],
                        axis=1)

    def names(self) -> tuple[str, ...]:
        """Name of each piece (obstacle names, 'boundary'); empty without a yard."""
        return () if self.pieces is None else self.pieces.names
