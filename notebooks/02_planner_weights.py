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
# # 02 · Planner weights: length, heading, smoothness
#
# The planner minimises
#
#     J = w_length · L  +  w_heading · Δψ²  +  w_smoothness · ∫ (dκ/ds)² ds
#
# over the free control points of the chosen curve model, subject to R ≥ R_min on the whole
# curve (certified after the solve) and the start and goal poses (the end heading within its
# tolerance, Δψ its deviation). `continuity` chooses `g1` (tangent-continuous, the paper's
# joints: curvature may jump) or `g2` (curvature-continuous, |dκ/ds| bounded by what the
# truck can steer).
#
# Each run goes through `scenarios.load` with dotted overrides and
# `scenarios.plan_scenario`, exactly what `semipark plan --set ...` does, and shows
# the path, its curvature and heading profiles (`scenarios.figure_path_profiles`), the
# length beside the Dubins lower bound and the certified radius.
#
# **In Jupyter** the controls below plan only when you press *Run*: moving a slider never
# starts a solve. **Headless** (with `CI` set, or without ipywidgets) the notebook makes one
# run with the defaults instead. It ends with a small sweep of the smoothness weight: length
# against curvature smoothness.

# %%
import os

import numpy as np
from IPython.display import Markdown, clear_output, display

from planner import dubins_lower_bound, metrics
from scenarios import (
    draw_slot,
    figure_path_profiles,
    load,
    new_figure,
    plan_scenario,
    plan_task,
    plane_axes,
    sampled_path,
    show,
)

FAST = bool(os.environ.get("CI"))
try:
    import ipywidgets as widgets
except ImportError:  # the notebook still runs, with the default run only
    widgets = None




# %% [markdown]
# ## Settings
#
# `DEFAULTS` are the values of the headless run and the sliders' starting positions: the
# scenario's own planner settings, the G2 hybrid, the smooth path a truck can follow without
# stopping to steer (several seconds to plan; `g1` plans in a fraction of a second). With
# `CI` set the closing sweep is three `g1` points.

# %%
SCENARIO = "paper-perpendicular"
EXTRA_OVERRIDES: list[str] = []  # any dotted key, e.g. ["start.heading_deg=20"]
DEFAULTS = {
    "model": "hybrid",
    "continuity": "g2",
    "length": 1.0,
    "heading": 10.0,
    "smoothness": 1.0,
    "min_radius_m": 15.0,
}
INTERACTIVE = widgets is not None and not FAST

# The closing sweep: the smoothness weight over these values, the other settings as DEFAULTS.
SWEEP_VALUES = [0.0, 100.0, 1e4] if FAST else [0.0, 1.0, 10.0, 100.0, 1e3, 1e4]
SWEEP_CONTINUITIES = ["g1"] if FAST else ["g1", "g2"]


# %% [markdown]
# ## One run
#
# `plan_with` turns the settings into scenario overrides and plans; `report` shows the
# result. A plan that fails says why (its status and reason) instead of drawing a path.


# %%
def overrides_for(model, continuity, length, heading, smoothness, min_radius_m):
    """The dotted overrides that select these planner settings."""
    return [*EXTRA_OVERRIDES, f"planner.model={model}", f"planner.continuity={continuity}",
            f"planner.weights.length={length}", f"planner.weights.heading={heading}",
            f"planner.weights.smoothness={smoothness}", f"planner.min_radius_m={min_radius_m}"]


def plan_with(**settings):
    """Plan the scenario with these settings: (scenario, PlanResult)."""
    scenario = load(SCENARIO, overrides_for(**settings))
    return scenario, plan_scenario(scenario)


def roughness(curve, nodes=64):
    """∫ (dκ/ds)² ds inside the pieces [1/m³]: the objective's smoothness term, measured."""
    pw = curve.to_bezier()
    x, w = np.polynomial.legendre.leggauss(nodes)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    total = 0.0
    for k in range(pw.n_segments):
        u = k + x
        d1 = pw.derivative(u, 1)
        total += float(np.sum(w * metrics.curvature_rate(pw, u) ** 2 * np.hypot(*d1.T)))
    return total


def report(scenario, result):
    """Status line, numbers, the path in the plane and its curvature/heading profiles."""
    head = f"**{result.model}/{result.continuity}: {result.status}** — {result.reason}"
    if not result.success:
        display(Markdown(head))
        return
    jumps = metrics.joint_curvature_jumps(result.curve)
    sharpness = (f"{result.max_sharpness_per_m2:.4f} 1/m²"
                 if np.isfinite(result.max_sharpness_per_m2) else "— (g1: κ jumps)")
    display(Markdown("\n".join([
        head, "",
        "| length | Dubins bound | ratio | certified R | max dκ/ds | ∫(dκ/ds)² ds | "
        "largest curvature jump | end heading | time |",
        "|---|---|---|---|---|---|---|---|---|",
        f"| {result.length_m:.2f} m | {result.lower_bound_length_m:.2f} m | "
        f"{result.length_ratio:.4f} | {result.min_radius_m:.2f} m | "
        f"{sharpness} | {roughness(result.curve):.3g} 1/m³ | "
        f"{(jumps.max() if jumps.size else 0.0):.4f} 1/m | {result.end_heading_deg:.2f}° | "
        f"{result.solve_time_s:.2f} s |"])))
    task = plan_task(scenario)
    bound = dubins_lower_bound(task.start_xy, task.start_heading_rad, task.goal_xy,
                               task.goal_heading_rad, task.heading_tolerance_rad,
                               task.min_radius_m).sample(0.25)
    samples = result.sample(0.1)
    fig, ax = plane_axes(f"{result.model}/{result.continuity}: {result.length_m:.2f} m",
                         figsize=(6, 6.5))
    sl = scenario.slot
    draw_slot(ax, sl.x_m, sl.y_m, sl.heading_deg, sl.width_m, sl.depth_m)
    ax.plot(bound["x"], bound["y"], "k--", linewidth=1.0, label="Dubins (lower bound)")
    ax.plot(samples["x"], samples["y"], color="tab:blue", linewidth=2.0, label="planned")
    for i, segment in enumerate(result.curve.to_bezier().segments):
        pts = np.asarray(segment.control_points)
        ax.plot(pts[:, 0], pts[:, 1], "o:", color="tab:orange", ms=3, linewidth=0.7,
                label="control points" if i == 0 else None)
    ax.legend(fontsize=8, loc="lower left")
    show(fig)
    show(figure_path_profiles(sampled_path(result), scenario.planner.min_radius_m))


# %% [markdown]
# ## Explore
#
# Set the weights (logarithmic sliders), R_min, the continuity and the model, then press
# **Run**. Things to try: a large smoothness weight lengthens the path and spreads the
# curvature change out; with `g1` it also pushes curvature jumps into the joints, which the
# smoothness term does not see. The heading weight matters when the goal allows a heading
# tolerance (the default scenario allows ±5°). A larger R_min needs a longer path.

# %%
if widgets is not None:
    log_slider = dict(min=-2, max=6, step=0.25, readout_format=".3g", continuous_update=False)
    controls = {
        "model": widgets.Dropdown(options=["quadratic", "cubic", "bspline", "hybrid"],
                                  value=DEFAULTS["model"], description="model"),
        "continuity": widgets.ToggleButtons(options=["g1", "g2"],
                                            value=DEFAULTS["continuity"],
                                            description="continuity"),
        "length": widgets.FloatLogSlider(value=DEFAULTS["length"], description="w_length",
                                         **{**log_slider, "min": -1, "max": 2}),
        "heading": widgets.FloatLogSlider(value=DEFAULTS["heading"], description="w_heading",
                                          **log_slider),
        "smoothness": widgets.FloatLogSlider(value=max(DEFAULTS["smoothness"], 0.01),
                                             description="w_smooth", **log_slider),
        "min_radius_m": widgets.FloatSlider(value=DEFAULTS["min_radius_m"], min=8.0, max=25.0,
                                            step=0.5, description="R_min [m]",
                                            continuous_update=False),
    }
    run_button = widgets.Button(description="Run", button_style="primary", icon="play")
    output = widgets.Output()

    def run_current(_button=None):
        """Plan with the controls' current values (only when Run is pressed)."""
        values = {name: control.value for name, control in controls.items()}
        with output:
            clear_output(wait=True)
            print("planning ...")
            scenario, result = plan_with(**values)
            clear_output(wait=True)
            report(scenario, result)

    run_button.on_click(run_current)

if INTERACTIVE:
    display(widgets.VBox([*controls.values(), run_button, output]))
    run_button.click()  # the first result, with the defaults
else:  # headless: one run with the defaults, shown directly
    report(*plan_with(**DEFAULTS))

# %% [markdown]
# ## Trade-off: length against curvature smoothness
#
# The smoothness weight over `SWEEP_VALUES`, everything else as `DEFAULTS`, for each
# continuity in `SWEEP_CONTINUITIES`. Left: the measured smoothness term ∫(dκ/ds)² ds against
# the length (the Dubins bound dotted); right: the largest curvature jump at a joint, which
# the smoothness term does not count (zero for `g2` by construction).

# %%
sweep = []
for continuity in SWEEP_CONTINUITIES:
    for value in SWEEP_VALUES:
        _, r = plan_with(**{**DEFAULTS, "continuity": continuity, "smoothness": value})
        sweep.append((continuity, value, r))

rows = ["| continuity | w_smooth | status | length [m] | ∫(dκ/ds)² ds [1/m³] | largest jump [1/m] "
        "| time [s] |", "|---|---|---|---|---|---|---|"]
for continuity, value, r in sweep:
    if r.success:
        jumps = metrics.joint_curvature_jumps(r.curve)
        rows.append(f"| {continuity} | {value:g} | {r.status} | {r.length_m:.3f} | "
                    f"{roughness(r.curve):.3g} | {(jumps.max() if jumps.size else 0.0):.4f} | "
                    f"{r.solve_time_s:.2f} |")
    else:
        rows.append(f"| {continuity} | {value:g} | {r.status} | — | — | — | "
                    f"{r.solve_time_s:.2f} |")
display(Markdown("\n".join(rows)))

fig, (ax_s, ax_j) = new_figure(1, 2, figsize=(11, 4))
for continuity in SWEEP_CONTINUITIES:
    ok = [(v, r) for c, v, r in sweep if c == continuity and r.success]
    if not ok:
        continue
    lengths = [r.length_m for _, r in ok]
    rough = [roughness(r.curve) for _, r in ok]
    jumps = [float(np.max(metrics.joint_curvature_jumps(r.curve), initial=0.0)) for _, r in ok]
    ax_s.plot(lengths, rough, "o-", label=continuity)
    ax_j.plot(lengths, jumps, "o-", label=continuity)
    for (value, _), x, y in zip(ok, lengths, rough, strict=True):
        ax_s.annotate(f"{value:g}", (x, y), textcoords="offset points", xytext=(4, 4),
                      fontsize=7)
bounds = [r.lower_bound_length_m for _, _, r in sweep if r.success]
for ax in (ax_s, ax_j):
    if bounds:
        ax.axvline(min(bounds), color="k", linestyle=":", label="Dubins bound")
    ax.set_xlabel("length [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
ax_s.set_yscale("log")
ax_s.set_ylabel("∫ (dκ/ds)² ds [1/m³]")
ax_s.set_title("smoothness term against length (labels: w_smooth)")
ax_j.set_ylabel("largest curvature jump at a joint [1/m]")
ax_j.set_title("what the smoothness term does not see")
show(fig)
