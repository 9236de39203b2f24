"""The C sources of the RTI step that depend on the formulation: ``rti_step.h`` (dimensions,
parameter layout, the step's signature), ``rti_data.c`` (bounds and limits) and the edit of
CasADi's generated C (qrqp's KKT memo). Shared by the ``rti-c`` backend (:mod:`tracker.rti_c`)
and the stand-alone package (:mod:`tracker.rti_export`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from tracker.formulation import Formulation
from tracker.qp_check import QP_FEAS_TOL
from tracker.qrqp_memo import patch
from tracker.settings import PHASES, TrackerSettings
from vehicle.kinematics import NU, NX

__all__ = ["C_DIR", "LIBRARY_NAME", "PARAMETER_MEANING", "ROLES", "data_text", "header_text",
           "source_transform"]

LIBRARY_NAME = "semipark_rti"
"""Stem of the generated C file and of the cached library."""
ROLES = ("qp_data", "qp", "qp_warm", "a_dw", "F")
"""The step's Functions, by role: QP data at the linearisation point, the cold and the
warm-started QP solve, A·Δw for the step check, and the prediction model."""
C_DIR = Path(__file__).parent / "c"
"""The hand-written C: the step around the generated functions and the case runner."""
PARAMETER_MEANING = {
    "x0": "measured state (x [m], y [m], tractor heading [rad], trailer heading [rad], "
          "steering angle [rad], clamped to the steering limit)",
    "v_prev": "speed applied over the previous step [m/s] (the acceleration bound)",
    "tractor": "reference tractor rear axle per stage k = 0..N, stage-major (x [m], y [m], "
               "heading [rad]); headings unwrapped onto the measured tractor heading",
    "trailer": "reference trailer axle per stage, like tractor; headings unwrapped onto the "
               "measured trailer heading",
    "hitch": "reference hitch angle per stage [rad]",
    "steer": "reference steering angle per stage [rad]",
    "speed": "reference speed per step k = 0..N-1 [m/s]",
    "Qp": "square roots of the stage weights on (lon, lat, heading) tractor, (lon, lat, "
          "heading) trailer, hitch, steer",
    "Rp": "square roots of the stage weights on (speed error, steer rate, acceleration)",
    "Qt": "square roots of the terminal weights, order as Qp",
    "Rt": "square roots of the weights on the last input, order as Rp",
    "lengths": "the prediction model's (L0, a, L1) [m]: tractor wheelbase, coupling offset "
               "ahead of the tractor rear axle, kingpin to trailer axle",
    "lines": "separating lines (n_x, n_y, offset) per stage k = 1..N, body (tractor, "
             "trailer) and line slot: every corner p of the body keeps n.p - offset + s >= 0 "
             "with its slack s (at RTI_W_SLACK in w, priced linearly); (0, 0, -1): unused",
    "travel": "per stage k = 1..N and body: the row's allowance per m/s of the speed into "
              "the stage, signed with the phase's direction (the rows subtract "
              "travel * v_{k-1}); 0: the lines kept at the stages only",
}
"""What each slice of the step's parameter vector holds."""


def _c_array(name: str, values: np.ndarray) -> str:
    body = ",\n    ".join(", ".join(_c_double(v) for v in values[i:i + 4])
                         for i in range(0, values.size, 4))
    return f"const casadi_real {name}[{values.size}] = {{\n    {body}\n}};\n"


def _c_double(value: float) -> str:
    if np.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))  # shortest repr: reads back to the same double


def _layout_comment(form: Formulation) -> list[str]:
    """The header's opening comment: w's layout and each parameter slice's meaning."""
    lines = [
        "/* semipark's RTI tracker step: dimensions, parameters, signature.",
        " *",
        f" * Horizon N = {form.N} steps of {form.dt} s. Decision vector w, stage-ordered:",
        " * (x_0, u_0, x_1, u_1, ..., x_N), x = (x, y, tractor heading, trailer heading,",
        " * steering angle), u = (speed [m/s], steering rate [rad/s]).",
        " *",
        " * The parameter vector p (RTI_NP values) packs, at the offsets RTI_P_<NAME>:",
    ]
    for name, sl in form.slices.items():
        text = f"{name} [{sl.start}, {sl.stop}): {PARAMETER_MEANING[name]}"
        lines += textwrap.wrap(text, 92, initial_indent=" *   ", subsequent_indent=" *       ")
    return [*lines,
            " * Phases: " + ", ".join(f"{i} {ph}" for i, ph in enumerate(PHASES)) + " (weights",
            " * and speed direction; a phase change starts cold).",
            " */"]


def _defines(form: Formulation, functions: dict[str, ca.Function],
             settings: TrackerSettings) -> list[str]:
    """The header's dimensions, tolerances and offsets."""
    qd = functions["qp_data"]
    lines = [
        "#ifndef SEMIPARK_RTI_STEP_H",
        "#define SEMIPARK_RTI_STEP_H",
        f'#include "{LIBRARY_NAME}.h"',
        "",
        f"#define RTI_N {form.N}",
        f"#define RTI_NX {NX}",
        f"#define RTI_NU {NU}",
        f"#define RTI_NW {form.nw}",
        f"#define RTI_NG {form.lbg.size}",
        f"#define RTI_NP {form.n_params}",
        f"#define RTI_NS {form.n_lines}",
        f"#define RTI_W_SLACK {form.w_slack}",
        f"#define RTI_NNZ_H {qd.nnz_out(0)}",
        f"#define RTI_NNZ_A {qd.nnz_out(2)}",
        f"#define RTI_WARMUP_ITERATIONS {settings.rti_warmup_iterations}",
        f"#define RTI_QP_FEAS_TOL {_c_double(QP_FEAS_TOL)}",
        f"#define RTI_ACCEL_DT {_c_double(form.limits.accel_mps2 * form.dt)}",
    ]
    lines += [f"#define RTI_P_{name.upper()} {sl.start}" for name, sl in form.slices.items()]
    lines += [f"#define RTI_G_{name.upper()} {sl.start}"
              for name, sl in form.constraint_groups.items()]
    return lines


_DECLARATIONS = "\n".join([
    '',
    '/* Bounds of w and of the constraints g (initial, dynamics, hitch, accel), and each',
    " * phase's speed bounds (rti_data.c). */",
    'extern const casadi_real RTI_LBX[RTI_NW], RTI_UBX[RTI_NW];',
    'extern const casadi_real RTI_LBG[RTI_NG], RTI_UBG[RTI_NG];',
    'extern const casadi_real RTI_SPEED_LO[3], RTI_SPEED_HI[3];',
    '',
    "/* The controller's memory between steps: the last plan and QP multipliers. */",
    'typedef struct {',
    '    casadi_real w[RTI_NW];      /* the last accepted plan (the warm start) */',
    "    casadi_real lam_x[RTI_NW];  /* multipliers of the last QP's bounds */",
    "    casadi_real lam_a[RTI_NG];  /* multipliers of the last QP's constraints */",
    '    int have_plan, have_lam;',
    "    int phase;                  /* the plan's phase, -1 none */",
    '    int failures;               /* failed steps in a row */',
    '} rti_memory;',
    '',
    '/* The pieces of rti_step, for a caller that keeps its own plan (the Python',
    ' * tracker): the warm start (w_prev NULL: cold, the model rolled forward at the',
    ' * reference speeds; else w_prev shifted one stage), x_0 set to the measured state',
    ' * and clipped to [lbx, ubx]; and the SQP iterations from it (*iterations in: the',
    ' * most, out: done), lam_x/lam_a/have_lam the active set in and out, codes the',
    " * last QP's warm and cold attempts (RTI_NOT_TRIED: not tried). 0 on success. */",
    '#define RTI_NOT_TRIED (-100)',
    'int rti_guess(const casadi_real* w_prev, const casadi_real* p, const casadi_real* lbx,',
    '              const casadi_real* ubx, casadi_real* guess);',
    'int rti_iterate(casadi_real* w, const casadi_real* p, const casadi_real* lbx,',
    '                const casadi_real* ubx, casadi_real* lam_x, casadi_real* lam_a,',
    '                int* have_lam, int* iterations, int* codes);',
    '/* Both in one call (one crossing for the Python tracker): the warm start into',
    ' * guess, then the iterations on w from it; ints: have_lam, iterations, codes[2]',
    ' * as above. */',
    'int rti_solve(const casadi_real* w_prev, const casadi_real* p, const casadi_real* lbx,',
    '              const casadi_real* ubx, casadi_real* guess, casadi_real* w,',
    '              casadi_real* lam_x, casadi_real* lam_a, int* ints);',
    '',
    '/* Forget the plan (before the first step). */',
    'void rti_reset(rti_memory* m);',
    '',
    '/* One control step. p: the RTI_NP parameters above; phase: 0, 1 or 2;',
    ' * u (out): (speed [m/s], steering rate [rad/s]) to apply over the next step;',
    ' * iterations (out): SQP iterations done. Returns 0 on a solved, checked step;',
    " * otherwise the failing QP's code, and u is the previous plan shifted by one step",
    ' * (or braking at the acceleration limit without one). Not reentrant: the QP',
    ' * work space is static. */',
    'int rti_step(rti_memory* m, const casadi_real* p, int phase, casadi_real* u,',
    '             int* iterations);',
    '',
    '#endif',
    '',
])


def header_text(formulation: Formulation, functions: dict[str, ca.Function],
                settings: TrackerSettings) -> str:
    """``rti_step.h``: dimensions, parameter layout, bounds and the step's signature."""
    lines = [*_layout_comment(formulation), *_defines(formulation, functions, settings)]
    return "\n".join(lines) + "\n" + _DECLARATIONS


def data_text(formulation: Formulation) -> str:
    """``rti_data.c``: this formulation's bounds of w and g, each phase's speed bounds."""
    form = formulation
    lo = np.array([form.speed_limits[ph][0] for ph in PHASES])
    hi = np.array([form.speed_limits[ph][1] for ph in PHASES])
    return ("/* Bounds and limits of this formulation (generated by semipark). */\n"
            "#include <math.h>\n\n#include \"rti_step.h\"\n\n"
            + _c_array("RTI_LBX", form.lbx) + _c_array("RTI_UBX", form.ubx)
            + _c_array("RTI_LBG", form.lbg) + _c_array("RTI_UBG", form.ubg)
            + _c_array("RTI_SPEED_LO", lo) + _c_array("RTI_SPEED_HI", hi))



def source_transform(formulation: Formulation) -> Callable[[str], str]:
    """The edit of the step's generated C: qrqp's KKT memo (:mod:`tracker.qrqp_memo`)."""
    nz = formulation.nw + formulation.lbg.size

    def transform(source: str) -> str:
        return patch(source, nz)[0]

    return transform
