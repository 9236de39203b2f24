"""The alley dock's stages, each a function from one frozen value object to the next.

    Seed ─► attempt ─► Attempt ─► coarse ─► Coarse (a better Seed, or None: infeasible)
         ─► warm_start ─► Warm ─► fine ─► AlleySolution ─► certify ─► Outcome
         ─► tighten ─► Tightened (new Bounds, or give up) ─► warm_start ...

What every stage shares is the :class:`AlleySetup` (the task in its canonical frame,
:mod:`planner.manoeuvres.frame`, and the OCP's frame: that with the start at the origin; the yard's
pieces, the sharpness per direction, the built problems). The certificate runs on the task as
given, on the legs mapped back into its frame (:func:`certify`). The loop that
strings the stages together over seeds and numbers of legs is :mod:`planner.manoeuvres.alley`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from planner.certify.alley import Outcome, stop_axle
from planner.manoeuvres.alley_chains import certify_solution
from planner.manoeuvres.alley_seed import best_lines, init_lines, yard_pieces
from planner.manoeuvres.frame import MAP_AXES, TaskFrame, canonical
from planner.ocp.alley_ocp import AlleyOcp, AlleySolution, Seed, node_states
from planner.ocp.pieces import Piece, body_corners, bucket, near, padded
from planner.ocp.store import Problems
from planner.settings import PlanSettings, PlanTask
from vehicle.params import VehicleParams
from vehicle.yard import BOUNDARY, Slot

__all__ = ["ALLEY_INTERVALS", "COARSE_INTERVALS", "END_CORRECTIONS", "INFEASIBLE", "MARGIN_M",
           "PRUNE_M", "AlleySetup", "Attempt", "Bounds", "Coarse", "Tightened", "Warm", "attempt",
           "certify", "coarse", "fine", "pieces_named", "setup", "tighten", "warm_start"]

ALLEY_INTERVALS = 24
"""Arc-length intervals per leg of the planner's OCP."""
PRUNE_M = 6.0
"""Pieces farther than this beyond the clearance from the seed's bodies are not constrained
(they are still certified, and added when the certificate finds them short)."""
MARGIN_M = 0.05
"""First margin over the clearance that the OCP keeps (m)."""
COARSE_INTERVALS = 8
"""Intervals per leg of the first, loose solve whose solution seeds the planner's OCP (0: none)."""
IPOPT_OPTIONS: dict[str, Any] = {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-3,
                                 "ipopt.bound_push": 1e-4, "ipopt.bound_frac": 1e-4}
"""Both solves start near a solution's shape (a seed, a coarse solution): a small fixed
barrier and iterates allowed close to their bounds take fewer iterations than the adaptive
barrier from the default interior push (``benchmarks/bench_alley.py`` measures it)."""
COARSE_OPTIONS = {**IPOPT_OPTIONS, "ipopt.tol": 1e-4, "ipopt.acceptable_tol": 1e-2}
COARSE_MAX_ITER = 150
"""Iteration limit of the coarse solve. A coarse problem IPOPT finds infeasible skips the
fine OCP for that seed, but the coarse grid is no relaxation of the fine one: with room for
the restoration phase to conclude (300 iterations), a 4-leg probe that the fine OCP solves
from the seed was given up; a coarse solve stopped here hands the seed to the fine OCP."""
INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed")
"""IPOPT's verdicts that a problem is (locally) infeasible."""
END_CORRECTIONS = 2
"""Rounds that correct the end target by the certified trailer's end error before the grid is
refined (:func:`tighten`)."""
_MAX_INTERVALS = 2 * ALLEY_INTERVALS
_HITCH_STEP_RAD = math.radians(0.5)
_Z_MARGIN = 2e-4
_U_MARGIN = 1e-3


@dataclass(frozen=True)
class AlleySetup:
    """What every stage shares: the task in its canonical frame, ``offset`` (its start) the
    OCP frame's origin there; the task as given and the map back into its frame."""

    task: PlanTask
    """The task in the canonical frame (:func:`planner.manoeuvres.frame.canonical`)."""
    settings: PlanSettings
    v: VehicleParams
    slot: Slot
    offset: np.ndarray
    stop: np.ndarray
    sigmas: dict[float, float]
    """Sharpness bound per direction (+1, −1): the steering rate at that speed."""
    pieces: list[Piece]
    planes: np.ndarray
    clearance: float
    problems: Problems
    """Owns the built OCPs (one per size bucket and number of legs)."""
    world: PlanTask
    """The task as given (its map frame): what the certificate and the result are in."""
    to_map: TaskFrame
    """The OCP's frame (canonical, start at the origin) in the task's map frame."""
    memo: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    """This plan's results that several seed sources share (the search's outcome), computed
    once per plan."""


@dataclass(frozen=True)
class Bounds:
    """What the OCP is asked to keep: the pieces per leg, the half-planes, the margins."""

    chosen: list[list[int]]
    """Per leg, the pieces its OCP constrains (indices into the setup's pieces)."""
    planes: np.ndarray
    hitch_max: float
    intervals: int
    margin: float = MARGIN_M
    z_max: float = 1.0 - _Z_MARGIN
    u_max: float = 1.0 - _U_MARGIN
    end_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Added to the OCP's end target (trailer axle x, y and heading, the OCP's frame): the
    certified trailer's end error of an earlier round, corrected (:func:`tighten`)."""
    corrections: int = 0
    """Rounds whose end target was corrected so far."""


@dataclass(frozen=True)
class Attempt:
    """One seed's attempt: the seed, the first bounds around it, and what its rounds share."""

    seed: Seed
    bounds: Bounds
    union: bool
    """Every leg constrains every leg's pieces (else each its own seed's)."""
    far: np.ndarray
    """A point far from everything: where unused piece slots are parked."""
    th_end: float
    """The slot's heading on the seed's branch (the end heading of the trailer)."""


@dataclass(frozen=True)
class Coarse:
    """The coarse solve: its solution and the fine OCP's start (None: IPOPT finds the coarse
    problem infeasible, and the fine OCP is not tried from this seed)."""

    sol: AlleySolution
    seed: Seed | None


@dataclass(frozen=True)
class Warm:
    """A built fine OCP, its pieces padded to the build and the decision vector to start at."""

    ocp: AlleyOcp
    polys: list[np.ndarray]
    w: np.ndarray


@dataclass(frozen=True)
class Tightened:
    """The bounds after a certificate's shortfall, and whether re-solving can help."""

    bounds: Bounds
    again: bool


def setup(world: PlanTask, settings: PlanSettings, problems: Problems,
          frame_free: bool = True) -> AlleySetup:
    """The shared setup of ``world`` (it has a vehicle and a slot), solved in its canonical
    frame (the one place the frame is chosen); ``frame_free`` False: in the map's axes (the
    start at the origin all the same)."""
    assert world.vehicle is not None and world.slot is not None
    task, frame = canonical(world) if frame_free else (world, MAP_AXES)
    assert task.vehicle is not None and task.slot is not None
    v = task.vehicle
    offset = np.asarray(task.start_xy, dtype=float)
    sig_f = task.sharpness_per_m2
    pieces, planes = yard_pieces(task, offset) if task.has_yard else ([], np.zeros((0, 3)))
    return AlleySetup(task, settings, v, task.slot, offset,
                      stop_axle(task.slot, v, task.stop_margin_m),
                      {1.0: sig_f, -1.0: sig_f * v.forward_speed_mps / v.reverse_speed_mps},
                      pieces, planes, task.yard.clearance_m if task.yard is not None else 0.0,
                      problems, world, frame.shifted(offset))


def pieces_named(su: AlleySetup, bounds: Bounds) -> tuple[str, ...]:
    """Names of the pieces some leg constrains."""
    return tuple(sorted({su.pieces[i].name for c in bounds.chosen for i in c}))


# ------------------------------------------------------------------------------ attempt


def _start_node(su: AlleySetup, d0: float) -> np.ndarray:
    """(x, y, φ, z, ψ) of the first node: φ the heading of travel, z = d·κ0·R_min."""
    t = su.task
    return np.array([0.0, 0.0, t.start_heading_rad + (0.0 if d0 > 0 else math.pi),
                     d0 * t.start_curvature * t.min_radius_m, t.start_hitch_rad])


def seed_corners(su: AlleySetup, sd: Seed) -> list[np.ndarray]:
    """Body corners ``(N+1, 2, 4, 2)`` at the seed's nodes, per leg."""
    return [body_corners(node_states(x, d), su.v)
            for x, d in zip(sd.nodes, sd.directions, strict=True)]


def pruned(su: AlleySetup, corners: list[np.ndarray], union: bool) -> Bounds:
    """Per leg the pieces that leg's seed bodies come within the clearance + PRUNE_M of (a leg
    far from a piece carries none of its lines), or with ``union`` every leg the pieces any
    leg comes that near; the half-planes any leg comes that near."""
    within = su.clearance + PRUNE_M
    chosen = [near(su.pieces, c, within) if su.pieces else [] for c in corners]
    if union:
        chosen = [sorted(set().union(*chosen))] * len(chosen)
    every = np.concatenate(corners).reshape(-1, 2)
    reach = (every @ su.planes[:, :2].T - su.planes[:, 2]).max(axis=0)
    return Bounds(chosen, su.planes[reach >= -within], su.v.hitch_limit_rad, ALLEY_INTERVALS)


def attempt(su: AlleySetup, sd: Seed, union: bool) -> Attempt:
    """Stage 1 (seed → attempt): the bounds around ``sd`` and the slot heading on its branch."""
    corners = seed_corners(su, sd)
    far = np.concatenate(corners).reshape(-1, 2).max(axis=0) + 200.0
    seed_th1 = float(sd.nodes[-1][-1, 2]) + math.pi  # the seed's branch of the slot heading
    th_end = seed_th1 + math.remainder(su.slot.heading_rad - seed_th1, 2 * math.pi)
    return Attempt(sd, pruned(su, corners, union), union, far, th_end)


# ------------------------------------------------------------------------------ solves


def build(su: AlleySetup, bounds: Bounds, legs: int, intervals: int | None = None,
          options: dict[str, Any] | None = None, max_iter: int | None = None) -> AlleyOcp:
    """The built OCP for these bounds' sizes (from the setup's store)."""
    k_obs = tuple(bucket(len(c), (0, 2, 4, 6, 8, 12, 16, 24, 32)) for c in bounds.chosen)
    n_v = bucket(max([su.pieces[i].vertices.shape[0] for c in bounds.chosen for i in c] + [3]),
                 (4, 8, 16))
    n_h = bucket(max(bounds.planes.shape[0], 1), (2, 4, 8, 16, 32, 64))
    s = su.settings
    return su.problems.build(AlleyOcp, intervals or bounds.intervals, k_obs, n_v,
                             s.cusp_steering == "continuous",
                             min(s.max_iter, max_iter or s.max_iter),
                             {**(options or IPOPT_OPTIONS), **s.solver_options}, n_h, legs)


def padded_pieces(su: AlleySetup, bounds: Bounds, ocp: AlleyOcp, far: np.ndarray
                  ) -> list[np.ndarray]:
    """Per leg its pieces padded to the build's size ``(K_leg, V, 2)``."""
    return [padded(su.pieces, c, k, ocp.vertices, far)
            for c, k in zip(bounds.chosen, ocp.pieces, strict=True)]


def solve(su: AlleySetup, bounds: Bounds, at: Attempt, ocp: AlleyOcp, w: np.ndarray,
          polys: list[np.ndarray]) -> AlleySolution:
    """One IPOPT run of ``ocp`` from ``w`` with the bounds' margin and limits."""
    planes = np.vstack([bounds.planes, np.tile([0.0, 0.0, 1e3],
                                               (ocp.half_planes - bounds.planes.shape[0], 1))])
    shift = bounds.end_shift
    p = ocp.parameters(su.v, su.task.min_radius_m, (su.sigmas[1.0], su.sigmas[-1.0]),
                       su.clearance + bounds.margin, su.stop - su.offset + np.array(shift[:2]),
                       at.th_end + shift[2], polys,
                       planes, su.settings.weights.length, su.settings.weights.smoothness)
    return ocp.solve(w, p, _start_node(su, at.seed.directions[0]), bounds.hitch_max,
                     0.8 * math.radians(su.settings.end_hitch_deg), bounds.z_max, bounds.u_max)


def pack(su: AlleySetup, ocp: AlleyOcp, sd: Seed, polys: list[np.ndarray],
         req: float = 0.0) -> np.ndarray:
    """The decision vector at ``sd`` with fresh separating lines for its nodes (the best
    separating axes, the bodies ``req`` beyond them where the gap allows, when ``sd`` is a
    solution already or keeps clear of the yard: ``separated``)."""
    corners = [body_corners(node_states(x, d), su.v)[1:]
               for x, d in zip(sd.nodes, sd.directions, strict=True)]
    pairs = list(zip(corners, polys, strict=True))
    lines = ([best_lines(c, pg, req) for c, pg in pairs] if sd.solved or sd.separated
             else [init_lines(c, pg) for c, pg in pairs])
    return ocp.pack(sd.nodes, sd.inputs, sd.lengths, lines)


def resampled(sd: Seed | AlleySolution, n: int, source: str = "coarse") -> Seed:
    """A seed or solution on another grid of ``n`` intervals per leg (nodes linear in s,
    inputs piecewise constant)."""
    nodes, inputs = [], []
    for x, u in zip(sd.nodes, sd.inputs, strict=True):
        m = u.size
        src, dst = np.linspace(0.0, 1.0, m + 1), np.linspace(0.0, 1.0, n + 1)
        nodes.append(np.column_stack([np.interp(dst, src, x[:, j]) for j in range(x.shape[1])]))
        inputs.append(u[np.minimum((np.arange(n) * m) // n, m - 1)])
    separated = isinstance(sd, Seed) and sd.separated
    return Seed(nodes, inputs, np.asarray(sd.lengths, dtype=float), sd.directions, source,
                separated=separated)


def coarse(su: AlleySetup, at: Attempt) -> Coarse:
    """Stage 2 (attempt → coarse): the seed improved by a loose solve on
    :data:`COARSE_INTERVALS` (few, cheap iterations do the global work), resampled to the fine
    grid; the seed itself when that solve stops without a solution; None when IPOPT finds the
    coarse problem infeasible (its nodes keep the same bounds, fewer of them: the fine OCP is
    not tried, which saves its costly infeasibility detection)."""
    ocp = build(su, at.bounds, len(at.seed.directions), COARSE_INTERVALS, COARSE_OPTIONS,
                COARSE_MAX_ITER)
    polys = padded_pieces(su, at.bounds, ocp, at.far)
    w = pack(su, ocp, resampled(at.seed, COARSE_INTERVALS), polys)
    sol = solve(su, at.bounds, at, ocp, w, polys)
    if sol.return_status in INFEASIBLE:
        return Coarse(sol, None)
    if not sol.solver_success:
        return Coarse(sol, at.seed)
    return Coarse(sol, resampled(sol, at.bounds.intervals))


def warm_start(su: AlleySetup, at: Attempt, bounds: Bounds, start: Seed, prev: Warm | None
               ) -> Warm:
    """Stage 3a (bounds → warm): the fine OCP for ``bounds`` and where it starts: ``prev``'s
    vector when the build is the same, else fresh separating lines at ``start`` (the first
    round) or at ``prev``'s nodes (resampled when the grid changed)."""
    ocp = build(su, bounds, len(at.seed.directions))
    polys = padded_pieces(su, bounds, ocp, at.far)
    if prev is not None and ocp is prev.ocp:
        return Warm(ocp, polys, prev.w)
    if prev is not None:
        nodes, inputs, lengths, _ = prev.ocp.unpack(prev.w)
        start = Seed(nodes, inputs, lengths, at.seed.directions, "warm", at.seed.solved)
    if any(u.size != ocp.n for u in start.inputs):  # a seed, or the last build, on another grid
        start = resampled(start, ocp.n, "warm")
    return Warm(ocp, polys, pack(su, ocp, start, polys, su.clearance + bounds.margin))


def fine(su: AlleySetup, at: Attempt, bounds: Bounds, warm: Warm) -> AlleySolution:
    """Stage 3b (warm → solution): the fine OCP solved from the warm start."""
    return solve(su, bounds, at, warm.ocp, warm.w, warm.polys)


def certify(su: AlleySetup, sol: AlleySolution) -> Outcome:
    """Stage 4 (solution → outcome): every leg certified, the whole motion checked, in the
    task's own frame."""
    return certify_solution(sol, su.world, su.settings, su.sigmas, su.to_map)


def _clearance_tightened(su: AlleySetup, bounds: Bounds, out: Outcome, refine: bool) -> Bounds:
    """The blocking pieces added to every leg; the margin raised when they all were and the
    grid is not to be refined."""
    yard = su.task.yard
    assert yard is not None
    names = set(out.cert.blocking(su.task))
    # the certificate names the piece, not the leg: every leg gets it
    blocking = [i for i, pc in enumerate(su.pieces) if pc.name in names]
    added = [i for c in bounds.chosen for i in blocking if i not in c]
    more_planes = BOUNDARY in names and bounds.planes.shape[0] < su.planes.shape[0]
    chosen = [c + [i for i in blocking if i not in c] for c in bounds.chosen]
    planes = su.planes if more_planes else bounds.planes
    margin = bounds.margin
    if not added and not more_planes and not refine:  # constrained, short between nodes
        margin += (yard.clearance_m - out.cert.clearance_m) + 0.01
    return replace(bounds, chosen=chosen, planes=planes, margin=margin)


def _end_corrected(su: AlleySetup, bounds: Bounds, out: Outcome) -> Bounds:
    """``bounds`` with the OCP's end target moved against the certified trailer's end error
    (in the OCP's frame): the OCP's RK4 trailer and the certified one (along the fitted
    chain) part by a small, smooth amount, which a target moved by it takes back on the same
    grid; the certificate still checks the true end."""
    v = su.v
    x, y, th0_w, th1_w = (float(c) for c in out.traces[-1].states[-1, :4])
    th0, th1 = (float(su.to_map.heading_to_local(h)) for h in (th0_w, th1_w))
    axle = (su.to_map.to_local(np.array([x, y]))
            + v.coupling_offset_m * np.array([math.cos(th0), math.sin(th0)])
            - v.trailer_wheelbase_m * np.array([math.cos(th1), math.sin(th1)]))
    err = axle - (su.stop - su.offset)
    err_th = math.remainder(th1 - su.slot.heading_rad, 2 * math.pi)
    dx, dy, dth = bounds.end_shift
    return replace(bounds, end_shift=(dx - float(err[0]), dy - float(err[1]), dth - err_th),
                   corrections=bounds.corrections + 1)


def tighten(su: AlleySetup, bounds: Bounds, out: Outcome) -> Tightened:
    """Stage 5 (outcome → bounds): tightened after a certificate shortfall (the OCP keeps its
    bounds at the nodes only); ``again`` False when re-solving cannot help."""
    # the OCP's RK4 trailer and the certified one part: the certificate's clearance is that
    # of another trailer path, which a corrected end target or a finer grid moves back; a
    # margin on top would over-tighten (in a gap with little slack, to infeasibility)
    ended_apart = bool({"end_position", "end_trailer_heading"} & set(out.failed))
    parted = ended_apart and bounds.corrections >= END_CORRECTIONS
    if ended_apart and not parted:
        bounds = _end_corrected(su, bounds, out)
    refine = parted and bounds.intervals < _MAX_INTERVALS
    if "clearance" in out.failed and su.task.yard is not None:
        bounds = _clearance_tightened(su, bounds, out, refine or ended_apart)
    if any(k.endswith(("curvature", "sharpness")) for k in out.failed):
        bounds = replace(bounds, z_max=bounds.z_max * (1.0 - 10 * _Z_MARGIN),
                         u_max=bounds.u_max * (1.0 - 10 * _U_MARGIN))
    if parted:  # a finer grid, once
        if not refine:
            return Tightened(bounds, False)
        bounds = replace(bounds, intervals=_MAX_INTERVALS)
    if "hitch" in out.failed:  # the nodes' bound lowered by the certified excess
        bounds = replace(bounds, hitch_max=bounds.hitch_max - (
            out.cert.max_hitch_rad - su.v.hitch_limit_rad + _HITCH_STEP_RAD))
    return Tightened(bounds, bounds.hitch_max > 0.5 * su.v.hitch_limit_rad)
