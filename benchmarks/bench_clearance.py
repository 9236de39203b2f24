"""Clearance certificate speed: pruned certificate, exact distances everywhere, shapely — as ratios.

One dock yard (three stalls each side, all occupied by rigs: 12 obstacles, plus 3 pillars and
the apron boundary) and one smooth 100 m motion across the apron, sampled at N states. Side by
side in one run, each the median of ``--repeats``:

- ``certify``: :func:`vehicle.clearance.certify_path_clearance` (pruned signed distances);
- ``exact``: :func:`vehicle.distance.yard_signed_distances` with no pruning, plus the same
  between-sample bound (it must give the same per-obstacle certificate);
- ``shapely``: ``shapely.distance`` of every body polygon to every obstacle and to the
  boundary ring (vectorised, gaps only — no penetration depth, no certificate): the baseline.

    python benchmarks/bench_clearance.py [--states 1000 10000] [--repeats 5] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LinearRing, Polygon

from vehicle.clearance import certify_path_clearance, path_moves
from vehicle.distance import yard_signed_distances
from vehicle.geometry import tractor_corners, trailer_corners
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams
from vehicle.yard import Obstacle, Slot, Yard, box_polygon, dock_yard

PARAMS = VehicleParams()
KAPPA = 0.03
LENGTH_M = 100.0


def bench_yard() -> Yard:
    """The benchmark's dock: 12 parked rig bodies, 3 pillars, apron 36 m × 120 m."""
    pillars = tuple(Obstacle(f"pillar-{i}", box_polygon(-30.0 + 30.0 * i, 30.0, 0.0, 1.0, 1.0))
                    for i in range(3))
    return dock_yard(Slot(0.0, 0.0, 90.0, 3.6, 17.0), clearance_m=0.3, apron_depth_m=36.0,
                     apron_half_width_m=60.0, stall_width_m=3.6, left=3, right=3,
                     occupied=(-3, -2, -1, 1, 2, 3), parked="rig", obstacles=pillars)


def motion(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n samples of a smooth forward motion across the apron (RK4 on the hitch ODE)."""
    s = np.linspace(0.0, LENGTH_M, n)
    states = np.zeros((n, 5))
    q = np.array([-45.0, 14.0, 0.0, 0.0])

    def slope(q: np.ndarray, arc: float) -> np.ndarray:
        k = KAPPA * math.cos(arc / 12.0)
        return np.array([math.cos(q[2]), math.sin(q[2]), k,
                         float(trailer_heading_slope(q[2], q[3], k, 1.0, PARAMS.lengths))])

    states[0, :4] = q
    h = s[1] - s[0]
    for i in range(1, n):
        a = s[i - 1]
        k1 = slope(q, a)
        k2 = slope(q + h / 2 * k1, a + h / 2)
        k3 = slope(q + h / 2 * k2, a + h / 2)
        k4 = slope(q + h * k3, a + h)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        states[i, :4] = q
    return s, states


def exact_certificate(s: np.ndarray, states: np.ndarray, yard: Yard) -> dict[str, float]:
    """Per-obstacle certified bound from unpruned distances (the same bound formula)."""
    c = yard_signed_distances(states, PARAMS, yard)
    move = path_moves(s, states, KAPPA, PARAMS)[:, None, :]
    bound = np.minimum(np.minimum(c[..., :-1], c[..., 1:]),
                       (c[..., :-1] + c[..., 1:] - move) / 2)
    return dict(zip(yard.names, (float(v) for v in bound.min(axis=(0, 2))), strict=True))


def shapely_gaps(states: np.ndarray, yard: Yard) -> np.ndarray:
    """Gap of every body polygon to every obstacle and the boundary ring (shapely 2 arrays)."""
    bodies = np.concatenate([shapely.polygons(tractor_corners(states, PARAMS)),
                             shapely.polygons(trailer_corners(states, PARAMS))])
    others = [Polygon(o.polygon) for o in yard.obstacles]
    if yard.boundary is not None:
        others.append(LinearRing(yard.boundary))
    return np.array([shapely.distance(bodies, other) for other in others])


def _median_s(call: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run(sizes: list[int], repeats: int) -> dict[str, Any]:
    yard = bench_yard()
    rows = []
    for n in sizes:
        s, states = motion(n)
        report = certify_path_clearance(s, states, KAPPA, PARAMS, yard)
        exact = exact_certificate(s, states, yard)
        agree = max(abs(report.by_obstacle_m[k] - v) for k, v in exact.items())
        t_cert = _median_s(partial(certify_path_clearance, s, states, KAPPA, PARAMS, yard),
                           repeats)
        t_exact = _median_s(partial(exact_certificate, s, states, yard), repeats)
        t_shapely = _median_s(partial(shapely_gaps, states, yard), repeats)
        rows.append({"states": n, "obstacles": len(yard.obstacles), "boundary": True,
                     "certified_min_m": report.min_m, "sampled_min_m": report.sampled_min_m,
                     "max_difference_to_exact_m": agree, "certify_ms": t_cert * 1e3,
                     "exact_ms": t_exact * 1e3, "shapely_ms": t_shapely * 1e3,
                     "exact_over_certify": t_exact / t_cert,
                     "shapely_over_certify": t_shapely / t_cert})
    return {"repeats": repeats, "cases": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    numbers = run(args.states, args.repeats)
    print(f"{'states':>7} {'certify':>10} {'exact':>10} {'shapely':>10} {'exact/cert':>11} "
          f"{'shapely/cert':>13} {'min (m)':>8} {'|Δ| exact':>10}")
    for r in numbers["cases"]:
        print(f"{r['states']:>7} {r['certify_ms']:>8.1f}ms {r['exact_ms']:>8.1f}ms "
              f"{r['shapely_ms']:>8.1f}ms {r['exact_over_certify']:>10.1f}x "
              f"{r['shapely_over_certify']:>12.1f}x {r['certified_min_m']:>8.3f} "
              f"{r['max_difference_to_exact_m']:>10.1e}")
    if args.json is not None:
        args.json.write_text(json.dumps(numbers, indent=2))


if __name__ == "__main__":
    main()
