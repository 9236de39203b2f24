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

*Between the samples.* The rows hold at the stages; between two stages a body point moves at
most Λ |v| dt, where Λ bounds |dp/ds| of every point of the body
(:func:`vehicle.clearance.point_speed_bounds`, from the curvature and hitch the step can
reach: the certificate's own bounds). A corner's distance c(t) to its line then stays above
(c_k + c_{k+1} − Λ |v| dt) / 2, so the row at stage k can ask
c_k >= keep + f Λ_k dt (|v_{k−1}| + a_max dt) / 2, Λ_k the larger of the two steps next to the
stage: the speed v_{k−1} is the NMPC's own decision (it may slow where room is short), and
|v_k| <= |v_{k−1}| + a_max dt covers the step after the stage. With f = 1 the predicted motion
keeps ``keep`` from the line everywhere, and a certificate of it at any finer sampling keeps
as much. A certificate at m samples a step (the driven check's, m =
:data:`vehicle.simulate.SUBSAMPLES`) subtracts f = 1/m of it from samples that, on a motion that
bends little within a step, lie as far as the stages; a smaller f than 1 is that, plus an
interior margin (``tracker.clearance_step_travel``). Λ is taken on the predicted states, like the
lines. :meth:`KeepClear.travel` gives f Λ_k dt / 2 per stage and body (the row's coefficient of
|v_{k−1}|); its a_max dt share is in the lines' offsets.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from tracker.samples import RefWindow
from vehicle.clearance import point_speed_bounds
from vehicle.geometry import tractor_corners, trailer_corners
from vehicle.params import Limits, VehicleParams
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
    between
        The control step [s], the limits kept and the share f in (0, 1] of the motion
        between the stages the rows ask for (module docstring); None: at the stages only.
    """

    def __init__(self, params: VehicleParams, yard: Yard | None, pieces: int,
                 keep_m: float, between: tuple[float, Limits, float] | None = None) -> None:
        self.params, self.n_pieces, self.keep_m = params, int(pieces), float(keep_m)
        self.between = between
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
        return self.rows(ref, lengths, predicted)[0]

    def rows(self, ref: RefWindow, lengths: Any,
             predicted: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The lines (as :meth:`lines`) and the travel coefficients (N, 2) of
        :meth:`travel` (zero without ``between`` or a yard)."""
        n = ref.tractor.shape[0] - 1
        out = np.empty((n, len(BODIES), self.n_pieces, 3))
        out[:] = INACTIVE_LINE
        travel = np.zeros((n, len(BODIES)))
        if self.pieces is None or self.n_pieces == 0:
            return out, travel
        states = self.reference_states(ref) if predicted is None else predicted
        if states.shape != (n + 1, 5):
            raise ValueError(f"predicted states must be ({n + 1}, 5), got {states.shape}")
        keep = np.full((n, len(BODIES)), self.keep_m)
        if self.between is not None:
            dt, limits, _ = self.between
            travel = self.travel(states, lengths)
            keep = keep + travel * limits.accel_mps2 * dt
        corners = self.corners(states, lengths)[1:]
        sep = separating_lines(corners, self.pieces.polygons)
        pick = nearest(sep.gap, self.n_pieces)  # (N, 2, m), m <= pieces
        self.chosen = pick
        m = pick.shape[-1]
        normal = np.take_along_axis(sep.normal, pick[..., None], axis=2)
        support = np.take_along_axis(sep.support, pick, axis=2)
        out[:, :, :m, :2] = normal
        out[:, :, :m, 2] = support + keep[:, :, None]
        return out, travel

    def travel(self, states: np.ndarray, lengths: Any) -> np.ndarray:
        """(N, 2): f Λ_k dt / 2 for stages k = 1..N and each body, Λ_k bounding how fast any
        point of the body moves per metre driven on the steps before and after stage k
        (the curvature from the steering the step can reach at the rate limit, the hitch
        bounded over the step at the speed limit: the driven certificate's bounds)."""
        if self.between is None:
            raise ValueError("travel needs the control step and the limits (between)")
        dt, limits, share = self.between
        L0, a, L1 = (float(v) for v in np.asarray(lengths, dtype=float).reshape(3))
        model = replace(self.params, tractor_wheelbase_m=L0, coupling_offset_m=a,
                        trailer_wheelbase_m=L1)
        d = np.abs(states[:, 4])
        stop = np.maximum(limits.max_steer_rad, np.maximum(d[:-1], d[1:]))
        delta = np.minimum((d[:-1] + d[1:] + limits.max_steer_rate_radps * dt) / 2, stop)
        kappa = np.tan(np.minimum(delta, 1.5)) / L0
        psi = np.abs((states[:, 2] - states[:, 3] + np.pi) % (2 * np.pi) - np.pi)
        ds = max(limits.forward_speed_mps, limits.reverse_speed_mps) * dt
        rate = kappa + np.sqrt(1 + (a * kappa) ** 2) / L1
        hitch = np.maximum(np.maximum(psi[:-1], psi[1:]), (psi[:-1] + psi[1:] + rate * ds) / 2)
        steps = np.stack(point_speed_bounds(kappa, model, hitch), axis=1)  # (N, 2)
        after = np.vstack([steps[1:], steps[-1:]])  # the step after stage N: as the one before
        return np.maximum(steps, after) * (share * dt / 2)

    @staticmethod
    def reference_states(ref: RefWindow) -> np.ndarray:
        """States (N+1, 5) on the reference's poses (tractor pose, trailer heading,
        steering)."""
        return np.column_stack([ref.tractor, ref.trailer[:, 2], ref.steer])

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
