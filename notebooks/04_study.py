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
# # 04 · A study's results
#
# `semipark study` plans and tracks the cross product of varied scenario keys and streams one
# JSON line per finished case to `results.jsonl`, for example
#
#     semipark study paper-perpendicular --vary start.heading_deg=0:30:4 \
#         --vary tracker.horizon=20,30 --out out/study
#
# This notebook reads such a file and plots it with the same functions the command uses
# (`scenarios.read_results`, `scenarios.study_rows`, `study_markdown`,
# `plot_against`), plus a few views of its own.
#
# Set `RESULTS` to a study folder or its `results.jsonl` (or the environment variable
# `SEMIPARK_STUDY`). Without one, the notebook first runs a tiny demonstration study in a
# temporary folder (two cases with `CI` set, a few more otherwise), so it always runs top to
# bottom.

# %%
import os
import shutil
import tempfile
from pathlib import Path

from IPython.display import Image, Markdown, display

from scenarios import (
    STUDY_RESULTS,
    build_cases,
    new_figure,
    parse_vary,
    plot_against,
    read_results,
    run_case,
    run_study,
    show,
    study_markdown,
    study_rows,
)

FAST = bool(os.environ.get("CI"))




# %% [markdown]
# ## Settings

# %%
RESULTS = os.environ.get("SEMIPARK_STUDY")  # e.g. "out/study" or "out/study/results.jsonl"

# The demonstration study, run only when RESULTS is not set: fast planner and tracker
# settings (tangent-continuous hybrid, RTI), the start heading varied.
DEMO_SCENARIO = "paper-perpendicular"
DEMO_BASE = ["planner.continuity=g1", "tracker.solver=rti"]
DEMO_VARY = ["start.heading_deg=0,20"] if FAST else ["start.heading_deg=0:30:4"]
DEMO_WORKERS = 1 if FAST else 2

# %% [markdown]
# ## Read (or first run) the study

# %%
scratch = Path(tempfile.mkdtemp(prefix="semipark-study-"))  # plots go here, never elsewhere
if RESULTS:
    path = Path(RESULTS)
    path = path / STUDY_RESULTS if path.is_dir() else path
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such results file; run `semipark study ... "
                                f"--out DIR` first, or leave RESULTS unset for a demo")
else:
    variations = [parse_vary(spec) for spec in DEMO_VARY]
    cases = build_cases(DEMO_SCENARIO, DEMO_BASE, variations)
    print(f"no RESULTS given: running a demonstration study of {len(cases)} case(s) "
          f"into {scratch}")
    run_study(DEMO_SCENARIO, cases, scratch, run_case, workers=DEMO_WORKERS)
    path = scratch / STUDY_RESULTS

records = sorted(read_results(path).values(), key=lambda r: r["index"])
keys = list(dict.fromkeys(k for r in records for k in r["varied"]))
print(f"{path}: {len(records)} case(s), varied: {', '.join(keys) or 'nothing'}")

# %% [markdown]
# ## The table
#
# One row per case: the varied values, the verdict, the headline metrics (what
# `summary.md` holds). Lengths in m, errors in m and degrees, step times in ms.

# %%
table = study_rows(records, keys)
display(Markdown(study_markdown(table, keys)))

# %% [markdown]
# Cases that did not park, and why (each record keeps the reason):

# %%
failed = [r for r in records if not r["parked"]]
if failed:
    for r in failed:
        print(f"case {r['index']} {r['varied']}: {r['status']}: {r['reason']}")
else:
    print("every case parked")

# %% [markdown]
# ## Metrics against each varied key
#
# `plot_against` draws the plan length, the forward cross-track error, the final lateral and
# heading errors, the largest hitch angle and the median step time against one key; green
# points parked, red ones did not.

# %%
for key in keys:
    display(Image(filename=str(plot_against(scratch, table, key))))

# %% [markdown]
# ## Where the time goes
#
# Planning and tracking wall time per case (tracking includes the plant simulation).

# %%
fig, ax = new_figure(figsize=(max(5.0, 0.6 * len(table)), 3.5))
labels = [", ".join(f"{row[k]}" for k in keys) or str(row["index"]) for row in table]
plan_t = [row["plan_time_s"] or 0.0 for row in table]
track_t = [row["track_time_s"] or 0.0 for row in table]
ax.bar(labels, plan_t, label="plan")
ax.bar(labels, track_t, bottom=plan_t, label="track")
ax.set_xlabel(", ".join(keys) or "case")
ax.set_ylabel("wall time [s]")
ax.tick_params(axis="x", rotation=20)
ax.grid(True, axis="y", alpha=0.3)
ax.legend(fontsize=8)
show(fig)

# %% [markdown]
# ## Path length against the lower bound
#
# Each planned length beside the Dubins bound of its case (no path with R ≥ R_min is
# shorter): the ratio shows how close the planner gets.

# %%
fig, ax = new_figure(figsize=(6, 4))
pairs = [(row["plan_lower_bound_m"], row["plan_length_m"], row["parked"]) for row in table
         if row["plan_length_m"] is not None and row["plan_lower_bound_m"] is not None]
if pairs:
    low, length, parked = zip(*pairs, strict=True)
    ax.scatter(low, length, c=["tab:green" if p else "tab:red" for p in parked], s=30)
    span = [min(low), max(length)]
    ax.plot(span, span, color="0.4", linestyle="--", label="length = lower bound")
    ax.legend(fontsize=8)
ax.set_xlabel("Dubins lower bound [m]")
ax.set_ylabel("planned length [m]")
ax.grid(True, alpha=0.3)
show(fig)

# %% [markdown]
# The scratch folder holds the demonstration study (if one ran) and the plots; it is kept for
# you to look at, except in CI.

# %%
if FAST:
    shutil.rmtree(scratch, ignore_errors=True)
else:
    print(f"demonstration study and plots: {scratch}")
