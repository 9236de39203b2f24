"""An alley-dock OCP solution's legs as G2 quintic chains: what its certificate takes.

Each leg's OCP nodes (x, y, φ, z = κ·R_min) become a G2 chain of Hermite quintics
(:func:`planner.ocp.smooth_ocp.quintic_chain`) in the OCP's frame (the canonical frame of
:mod:`planner.manoeuvres.frame` with the start at the origin), mapped into the task's frame
with the ends it must meet (:class:`planner.certify.alley.LegChain`);
:func:`certify_solution` hands them to :func:`planner.certify.alley.certify_chains`.
"""

from __future__ import annotations

import numpy as np

from planner.certify.alley import LegChain, Outcome, certify_chains
from planner.manoeuvres.frame import TaskFrame
from planner.ocp.alley_ocp import AlleySolution
from planner.ocp.smooth_ocp import OcpSolution, quintic_chain
from planner.settings import PlanSettings, PlanTask

__all__ = ["certify_solution", "leg_chains"]


def _leg_chain(sol: AlleySolution, i: int, r: float, sigma: float,
               to_map: TaskFrame) -> LegChain:
    nodes = sol.nodes[i]
    four = np.column_stack([nodes[:, :3], nodes[:, 3] / r])
    ocp = OcpSolution(x=sol.w, nodes=four, sharpness=sol.inputs[i] * sigma,
                      length_m=sol.lengths[i], objective=0.0, return_status=sol.return_status,
                      solver_success=sol.solver_success, iterations=sol.iterations,
                      solve_time_s=sol.solve_time_s)
    local = PlanTask(start_xy=tuple(nodes[0, :2]), start_heading_rad=float(nodes[0, 2]),
                     goal_xy=tuple(nodes[-1, :2]), goal_heading_rad=float(nodes[-1, 2]),
                     start_curvature=float(four[0, 3]), min_radius_m=r)
    curve = quintic_chain(ocp, local, sigma, end_curvature=float(four[-1, 3]))
    return LegChain(to_map.curve_to_world(curve), to_map.ends_to_world(local),
                    sol.directions[i], to_map.sign * float(four[-1, 3]))


def leg_chains(sol: AlleySolution, task: PlanTask, sigmas: dict[float, float],
               to_map: TaskFrame) -> list[LegChain]:
    """Every leg of ``sol`` as a chain in the task's frame (``sigmas``: sharpness per
    direction; ``to_map``: the OCP's frame in the task's)."""
    return [_leg_chain(sol, i, task.min_radius_m, sigmas[d], to_map)
            for i, d in enumerate(sol.directions)]


def certify_solution(sol: AlleySolution, task: PlanTask, settings: PlanSettings,
                     sigmas: dict[float, float], to_map: TaskFrame) -> Outcome:
    """Certify one OCP solution's legs in the task's frame, ``task`` the task as given (its
    map frame; :func:`planner.certify.alley.certify_chains`)."""
    return certify_chains(leg_chains(sol, task, sigmas, to_map), task, settings, sigmas)
