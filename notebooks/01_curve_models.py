# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 01 · Curve models: the paper's comparison, reproduced
#
# The paper compares four curve families for the forward leg of perpendicular parking, from
# the tractor's rear axle at (-10, 10), heading 0°, to (0, 50) at 90° in front of the slot,
# with a turning radius of at least R_min = 15 m:
#
# * **quadratic** Bezier: one free control point `P1` (§3.1),
# * **cubic** Bezier: the two leg lengths `L1, L2` (Table 2),
# * **B-spline**: an interpolating cubic through five data points (§3.3),
# * **hybrid**: cubic–quadratic–cubic, tangent-continuous joints (§3.4).
#
# This notebook re-evaluates every printed scheme *exactly* (`scenarios.paper.reproduce()`,
# the same code as `semipark paper`): lengths by adaptive quadrature, and minimum radii as
# **certified** lower bounds over the whole curve, not sampled. Then it puts them beside the
# **Dubins bound** (no path with R ≥ 15 m can be shorter) and beside the paths that semipark's
# planner optimises for each model (`scenarios.plan_scenario`, what `semipark track`
# plans).
#
# Everything runs top to bottom without interaction, in well under a minute (the G2 hybrid
# takes the longest to plan, several seconds).

# %%

import numpy as np
from IPython.display import Markdown, display

from planner import dubins_shortest, metrics
from scenarios import (
    draw_limit,
    draw_slot,
    load,
    new_figure,
    paper,
    plan_scenario,
    plane_axes,
    show,
)

START, GOAL, GOAL_HEADING_DEG, MIN_RADIUS_M = (paper.START, paper.GOAL, paper.GOAL_HEADING_DEG,
                                               paper.MIN_RADIUS_M)


def meets_task(entry, tolerance_deg=5.0):
    """R >= R_min everywhere, leaves along 0° and arrives within the tolerance of 90°."""
    return (entry.min_radius_m >= MIN_RADIUS_M and abs(entry.start_heading_deg) <= 1e-6
            and abs(entry.end_heading_deg - GOAL_HEADING_DEG) <= tolerance_deg)


def fmt(value, digits=2):
    """A table cell: numbers rounded, missing values as a dash."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "—"
    text = f"{value:.{digits}f}" if isinstance(value, float) else str(value)
    return text.replace("|", "\\|")  # a reason may hold |dκ/ds|


def table(header, rows):
    """A markdown table from a header and rows of cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in rows]
    return Markdown("\n".join(lines))


# %% [markdown]
# ## The paper's schemes, re-evaluated
#
# `paper.reproduce()` returns one `PaperEntry` per scheme: our exact length and certified minimum
# radius, the paper's printed values where it printed them, and a note wherever the two
# disagree (and why). Deterministic, a fraction of a second. A scheme *meets the task* when
# its certified radius is at least 15 m, it leaves along 0° and arrives within 5° of 90°.

# %%
report = paper.reproduce()
for family, entries in report.tables().items():
    display(Markdown(f"### {family}\n\n{report.notes[family]}"))
    display(table(
        ["scheme", "L [m]", "paper L", "R_min certified [m]", "paper R", "start heading [°]",
         "end heading [°]", "meets the task"],
        [[e.label, e.length_m, e.paper_length_m, e.min_radius_m, e.paper_min_radius_m,
          e.start_heading_deg, e.end_heading_deg, "yes" if meets_task(e) else "no"]
         for e in entries]))
    for e in entries:
        if e.note:
            display(Markdown(f"*{e.label}*: {e.note}"))

# %% [markdown]
# ## The lower bound
#
# The shortest path with curvature at most 1/R_min between two poses is a Dubins path (arcs
# of radius R_min and straights). Every curve of every family is at least that long, however
# its control points are chosen. From start heading 0° it turns left past 90° and back.

# %%
display(table(["start heading [°]", "shortest length with R ≥ 15 m [m]"],
              [[f"{h:g}", b] for h, b in report.dubins_bounds_m.items()]))
dubins = dubins_shortest(START, 0.0, GOAL, np.radians(GOAL_HEADING_DEG), MIN_RADIUS_M)
dubins_xy = dubins.sample(0.25)
print(f"Dubins word {dubins.word}, {dubins.total_length:.2f} m; straight line "
      f"{report.straight_line_m:.2f} m")

# %% [markdown]
# ## The schemes in the plane
#
# One panel per family: every scheme as a thin line, the ones that meet the task bold, the
# Dubins path dashed, the slot below the goal. Several schemes keep R ≥ 15 m only by missing
# a heading (the quadratic's single free point cannot set both; the B-spline's Scheme 2,
# which the paper rates feasible, arrives at 124°). The paper gives no hybrid control points:
# that one is semipark's reconstruction (see the note in its table).

# %%
slot = load("paper-perpendicular").slot
for family, entries in report.tables().items():
    fig, ax = plane_axes(f"{family}: the paper's schemes", figsize=(5.5, 6.0))
    draw_slot(ax, slot.x_m, slot.y_m, slot.heading_deg, slot.width_m, slot.depth_m)
    ax.plot(dubins_xy["x"], dubins_xy["y"], "k--", linewidth=1.0, label="Dubins (shortest)")
    for e in entries:
        pw = e.curve.to_bezier()
        pts = pw.point(np.linspace(0.0, pw.n_segments, 400))
        ok = meets_task(e)
        ax.plot(pts[:, 0], pts[:, 1], linewidth=2.2 if ok else 0.9,
                label=f"{e.label} (R {e.min_radius_m:.2f} m)")
    ax.legend(fontsize=6, loc="lower left")
    show(fig)

# %% [markdown]
# ## Length against certified radius
#
# The trade-off of the whole comparison in one plot. A drivable path lies right of the dashed
# line R = 15 m; nothing lies left of the Dubins bound (dotted). The paper's reported hybrid
# (40.5 m at R = 15.06 m, red cross) lies left of it: it cannot exist.

# %%
fig, ax = new_figure(figsize=(7, 5))
for family, entries in report.tables().items():
    ax.scatter([e.length_m for e in entries], [min(e.min_radius_m, 60.0) for e in entries],
               label=family, s=30)
ax.scatter([report.paper_hybrid["length_m"]], [report.paper_hybrid["min_radius_m"]],
           marker="x", color="red", s=80, label="paper's hybrid (reported)")
draw_limit(ax, MIN_RADIUS_M, label="R_min = 15 m")
ax.axvline(report.dubins_bounds_m[0.0], color="k", linestyle=":",
           label=f"Dubins bound {report.dubins_bounds_m[0.0]:.2f} m")
ax.set_xlabel("length [m]")
ax.set_ylabel("certified minimum radius [m] (clipped at 60)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
show(fig)

# %% [markdown]
# ## Curvature along the drivable schemes
#
# Curvature against arc length for the schemes whose certified radius is at least 15 m
# (whatever their headings). The hybrid's joints are
# only tangent-continuous (the paper's eqs. 14–15): its curvature *jumps*, which a truck can
# follow only by stopping to steer.


# %%
def profile(curve, n=600):
    """Arc length and curvature of a curve on a fine parameter grid."""
    pw = curve.to_bezier()
    u = np.linspace(0.0, pw.n_segments, n * pw.n_segments)
    steps = np.diff(pw.point(u), axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(steps[:, 0], steps[:, 1]))])
    return s, metrics.curvature(pw, u)


fig, ax = new_figure(figsize=(8, 4))
for family, entries in report.tables().items():
    for e in entries:
        if e.min_radius_m >= MIN_RADIUS_M:
            s, k = profile(e.curve)
            ax.plot(s, k, label=f"{family} {e.label}")
draw_limit(ax, 1.0 / MIN_RADIUS_M, label="±1/R_min")
draw_limit(ax, -1.0 / MIN_RADIUS_M)
ax.set_xlabel("arc length s [m]")
ax.set_ylabel("curvature [1/m]")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
show(fig)

# %% [markdown]
# ## The optimised paths
#
# The same task planned by semipark for each model and continuity, through the scenario
# `paper-perpendicular` (the paper's Table 1, end heading 90° ± 5°) and
# `scenarios.plan_scenario`, exactly as `semipark track` plans:
#
# * `g1`: tangent-continuous, like the paper;
# * `g2`: curvature-continuous with a bounded curvature rate (a truck steers at a finite rate).
#
# Every result carries its status, a one-sentence reason and the certified radius; a model
# that cannot meet the task says so (the quadratic has a single free point, the cubic cannot
# reach R = 15 m with its ends fixed). Change `COMBINATIONS` to plan other ones, or
# `OVERRIDES` to change the task (any dotted scenario key, as with `--set`).

# %%
OVERRIDES: list[str] = []  # e.g. ["start.heading_deg=20", "planner.min_radius_m=16"]
COMBINATIONS = [(m, c) for m in ("quadratic", "cubic", "bspline", "hybrid") for c in ("g1", "g2")]

optimised = {}
for model, continuity in COMBINATIONS:
    scenario = load("paper-perpendicular",
                    [*OVERRIDES, f"planner.model={model}", f"planner.continuity={continuity}"])
    optimised[model, continuity] = plan_scenario(scenario)

display(table(
    ["model", "continuity", "status", "L [m]", "R certified [m]", "L / Dubins", "time [s]",
     "reason"],
    [[m, c, r.status, r.length_m, r.min_radius_m, r.length_ratio, r.solve_time_s, r.reason]
     for (m, c), r in optimised.items()]))

# %% [markdown]
# The optimised paths in the plane, beside the paper schemes that meet the task and the
# Dubins path. The optimiser's lengths sit just above the Dubins bound.

# %%
fig, ax = plane_axes("optimised (solid) and paper (thin) paths", figsize=(7, 7.5))
draw_slot(ax, slot.x_m, slot.y_m, slot.heading_deg, slot.width_m, slot.depth_m)
ax.plot(dubins_xy["x"], dubins_xy["y"], "k--", linewidth=1.0,
        label=f"Dubins {dubins.total_length:.2f} m")
for (model, continuity), r in optimised.items():
    if r.success:
        samples = r.sample(0.25)
        ax.plot(samples["x"], samples["y"], linewidth=2.0,
                label=f"{model}/{continuity} {r.length_m:.2f} m")
for family, entries in report.tables().items():
    for e in entries:
        if meets_task(e):
            pw = e.curve.to_bezier()
            pts = pw.point(np.linspace(0.0, pw.n_segments, 400))
            ax.plot(pts[:, 0], pts[:, 1], linewidth=0.8, linestyle="-.",
                    label=f"paper {family} {e.label} {e.length_m:.2f} m")
ax.legend(fontsize=7, loc="lower left")
show(fig)

# %%
fig, ax = new_figure(figsize=(8, 4))
for (model, continuity), r in optimised.items():
    if r.success:
        samples = r.sample(0.1)
        ax.plot(samples["s"], samples["curvature"], label=f"{model}/{continuity}")
draw_limit(ax, 1.0 / MIN_RADIUS_M, label="±1/R_min")
draw_limit(ax, -1.0 / MIN_RADIUS_M)
ax.set_xlabel("arc length s [m]")
ax.set_ylabel("curvature [1/m]")
ax.set_title("optimised paths: curvature (g1 jumps at joints, g2 ramps)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
show(fig)
