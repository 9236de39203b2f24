"""Re-planning at the alley dock's cusp: ``Planner.plan_remaining`` beside the whole plan.

``dock-alley`` is planned whole by a held :class:`planner.Planner` (``--repeats`` times after
a first plan that builds its problems); then, with the same Planner, the remaining reverse leg
is re-planned from the planned cusp at rest, warm from the planned leg, for the nominal
trailer and for trailers scaled by ``--scales``. Printed: each run's status, the reverse leg's
length against the planned one, the wall time and its ratio to the whole plan's median (one
process, side by side: on a loaded machine only the ratios mean something).

``--perturbed N`` then re-plans from ``N`` cusp states drawn (seeded by ``--seed``) around the
planned one: position ±5 cm in x and y, tractor heading ±0.5°, hitch ±0.5°, trailer length
±10 % (uniform; case 0 is the planned cusp itself). Each is re-planned with the yard and, as a
relaxation (the same certificates without obstacles), without it: a case that fails even then
cannot be docked in one reverse leg at R_min from there, as far as IPOPT can tell (a local
verdict). Printed: one line per case and how many re-plans were accepted (certified).

    python benchmarks/bench_replan.py [--repeats 3] [--scales 1.0 1.1] [--perturbed 20]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time

import numpy as np

from planner import Planner, PlanResult, PlanTask
from scenarios.spec.convert import plan_settings, plan_task
from scenarios.spec.loader import load

POSITION_M = 0.05
HEADING_DEG = 0.5
HITCH_DEG = 0.5
TRAILER_SCALE = 0.10


@dataclasses.dataclass(frozen=True)
class Perturbation:
    """A cusp state off the planned one (metres, degrees) and a trailer length scale."""

    dx_m: float = 0.0
    dy_m: float = 0.0
    heading_deg: float = 0.0
    hitch_deg: float = 0.0
    trailer_scale: float = 1.0


def perturbations(count: int, seed: int) -> list[Perturbation]:
    """``count`` perturbations, the first none, the rest uniform within the module's bounds."""
    rng = np.random.default_rng(seed)
    out = [Perturbation()]
    for _ in range(count - 1):
        dx, dy = rng.uniform(-POSITION_M, POSITION_M, 2)
        heading, hitch = rng.uniform(-HEADING_DEG, HEADING_DEG), rng.uniform(-HITCH_DEG, HITCH_DEG)
        scale = 1.0 + rng.uniform(-TRAILER_SCALE, TRAILER_SCALE)
        out.append(Perturbation(float(dx), float(dy), float(heading), float(hitch), float(scale)))
    return out[:count]


def at_cusp(task: PlanTask, result: PlanResult, off: Perturbation = Perturbation()) -> PlanTask:
    """The task from the planned cusp at rest (the reverse leg's start curvature), moved by
    ``off`` and with its trailer scaled."""
    assert task.vehicle is not None
    s = result.legs[1].samples
    th0, th1 = float(s.tractor_heading_rad[0]), float(s.trailer_heading_rad[0])
    vehicle = dataclasses.replace(
        task.vehicle, trailer_wheelbase_m=off.trailer_scale * task.vehicle.trailer_wheelbase_m)
    return dataclasses.replace(
        task, start_xy=(float(s.x_m[0]) + off.dx_m, float(s.y_m[0]) + off.dy_m),
        start_heading_rad=th0 + math.radians(off.heading_deg),
        start_hitch_rad=th0 - th1 + math.radians(off.hitch_deg),
        start_curvature=float(s.curvature_per_m[0]), vehicle=vehicle)


def _timed(planner: Planner, task: PlanTask, result: PlanResult) -> tuple[PlanResult, float]:
    t0 = time.perf_counter()
    again = planner.plan_remaining(task, result.legs[1:])
    return again, time.perf_counter() - t0


def perturbed(planner: Planner, task: PlanTask, result: PlanResult, count: int,
              seed: int) -> None:
    """Re-plan from ``count`` perturbed cusps, with the yard and without; print the counts."""
    accepted = relaxed = 0
    for i, off in enumerate(perturbations(count, seed)):
        cusp = at_cusp(task, result, off)
        again, wall = _timed(planner, cusp, result)
        bare, _ = _timed(planner, dataclasses.replace(cusp, yard=None), result)
        accepted += again.success
        relaxed += bare.success
        clearance = f"{again.clearance_m:.3f} m" if again.success else "   -   "
        print(f"case {i:2d}  dx {off.dx_m:+.3f} dy {off.dy_m:+.3f} m  heading "
              f"{off.heading_deg:+.2f}°  hitch {off.hitch_deg:+.2f}°  trailer "
              f"x{off.trailer_scale:.3f}  {again.status:>12}  clearance {clearance}  "
              f"{wall:5.2f} s  without obstacles {bare.status}")
    print(f"perturbed    accepted {accepted} of {count} (seed {seed}); without obstacles "
          f"{relaxed} of {count}")


def main() -> None:
    """Run the comparison and print one line per run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scales", type=float, nargs="+", default=[1.0, 1.1])
    parser.add_argument("--perturbed", type=int, default=0, metavar="N")
    parser.add_argument("--seed", type=int, default=20)
    args = parser.parse_args()
    scenario = load("dock-alley")
    task, planner = plan_task(scenario), Planner(plan_settings(scenario))
    result = planner.plan(task)  # builds the problems
    planner.plan_remaining(at_cusp(task, result), result.legs[1:])  # builds the 1-leg OCP
    whole = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        result = planner.plan(task)
        whole.append(time.perf_counter() - t0)
    ref = statistics.median(whole)
    print(f"whole plan   {result.status:>12}  median {ref:.2f} s over {args.repeats}")
    planned = result.legs[1].length_m
    for scale in args.scales:
        for _ in range(args.repeats):
            again, wall = _timed(planner, at_cusp(task, result, Perturbation(
                trailer_scale=scale)), result)
            length = (f"{again.legs[-1].length_m / planned:.4f}" if again.legs else "  -   ")
            print(f"trailer x{scale:<5g} {again.status:>12}  length/planned {length}  "
                  f"{wall:.2f} s  x{wall / ref:.2f} of the whole plan")
    if args.perturbed > 0:
        perturbed(planner, task, result, args.perturbed, args.seed)


if __name__ == "__main__":
    main()
