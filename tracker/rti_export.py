"""The RTI tracker as a stand-alone C package: sources, header, Makefile, a case runner.

:func:`write_package` writes CasADi's generated C for the step's Functions
(``semipark_rti.c``/``.h``), the hand-written step around them (``rti_step.c``, the same
warm start, QP-step check and fallback as :mod:`tracker.backends`), ``rti_step.h`` (the step's
signature, every argument and the problem's dimensions), ``rti_data.c`` (bounds and limits of
this formulation), a ``Makefile`` and ``main.c``, which runs a recorded closed-loop case
(:func:`record_case`, :func:`write_case_csv`) and prints the step times.
"""

from __future__ import annotations

import shutil
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from tracker import nmpc
from tracker.backends import QP_FEAS_TOL
from tracker.codegen import DEFAULT_CFLAGS, generate
from tracker.formulation import Formulation
from tracker.nmpc import NmpcTracker
from tracker.rti_c import LIBRARY_NAME, ROLES, source_transform
from tracker.settings import PHASES, TrackerSettings
from vehicle.kinematics import NU, NX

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


def header_text(formulation: Formulation, functions: dict[str, ca.Function],
                settings: TrackerSettings) -> str:
    """``rti_step.h``: dimensions, parameter layout, bounds and the step's signature."""
    form = formulation
    qd = functions["qp_data"]
    groups = form.constraint_groups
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
    lines += [
        " * Phases: " + ", ".join(f"{i} {ph}" for i, ph in enumerate(PHASES)) + " (weights",
        " * and speed direction; a phase change starts cold).",
        " */",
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
        f"#define RTI_NNZ_H {qd.nnz_out(0)}",
        f"#define RTI_NNZ_A {qd.nnz_out(2)}",
        f"#define RTI_WARMUP_ITERATIONS {settings.rti_warmup_iterations}",
        f"#define RTI_QP_FEAS_TOL {_c_double(QP_FEAS_TOL)}",
        f"#define RTI_ACCEL_DT {_c_double(form.limits.accel_mps2 * form.dt)}",
    ]
    lines += [f"#define RTI_P_{name.upper()} {sl.start}" for name, sl in form.slices.items()]
    lines += [f"#define RTI_G_{name.upper()} {sl.start}" for name, sl in groups.items()]
    lines += [
        "",
        "/* Bounds of w and of the constraints g (initial, dynamics, hitch, accel), and each",
        " * phase's speed bounds (rti_data.c). */",
        "extern const casadi_real RTI_LBX[RTI_NW], RTI_UBX[RTI_NW];",
        "extern const casadi_real RTI_LBG[RTI_NG], RTI_UBG[RTI_NG];",
        "extern const casadi_real RTI_SPEED_LO[3], RTI_SPEED_HI[3];",
        "",
        "/* The controller's memory between steps: the last plan and QP multipliers. */",
        "typedef struct {",
        "    casadi_real w[RTI_NW];      /* the last accepted plan (the warm start) */",
        "    casadi_real lam_x[RTI_NW];  /* multipliers of the last QP's bounds */",
        "    casadi_real lam_a[RTI_NG];  /* multipliers of the last QP's constraints */",
        "    int have_plan, have_lam;",
        "    int phase;                  /* the plan's phase, -1 none */",
        "    int failures;               /* failed steps in a row */",
        "} rti_memory;",
        "",
        "/* The pieces of rti_step, for a caller that keeps its own plan (the Python",
        " * tracker): the warm start (w_prev NULL: cold, the model rolled forward at the",
        " * reference speeds; else w_prev shifted one stage), x_0 set to the measured state",
        " * and clipped to [lbx, ubx]; and the SQP iterations from it (*iterations in: the",
        " * most, out: done), lam_x/lam_a/have_lam the active set in and out, codes the",
        " * last QP's warm and cold attempts (RTI_NOT_TRIED: not tried). 0 on success. */",
        "#define RTI_NOT_TRIED (-100)",
        "int rti_guess(const casadi_real* w_prev, const casadi_real* p, const casadi_real* lbx,",
        "              const casadi_real* ubx, casadi_real* guess);",
        "int rti_iterate(casadi_real* w, const casadi_real* p, const casadi_real* lbx,",
        "                const casadi_real* ubx, casadi_real* lam_x, casadi_real* lam_a,",
        "                int* have_lam, int* iterations, int* codes);",
        "/* Both in one call (one crossing for the Python tracker): the warm start into",
        " * guess, then the iterations on w from it; ints: have_lam, iterations, codes[2]",
        " * as above. */",
        "int rti_solve(const casadi_real* w_prev, const casadi_real* p, const casadi_real* lbx,",
        "              const casadi_real* ubx, casadi_real* guess, casadi_real* w,",
        "              casadi_real* lam_x, casadi_real* lam_a, int* ints);",
        "",
        "/* Forget the plan (before the first step). */",
        "void rti_reset(rti_memory* m);",
        "",
        "/* One control step. p: the RTI_NP parameters above; phase: 0, 1 or 2;",
        " * u (out): (speed [m/s], steering rate [rad/s]) to apply over the next step;",
        " * iterations (out): SQP iterations done. Returns 0 on a solved, checked step;",
        " * otherwise the failing QP's code, and u is the previous plan shifted by one step",
        " * (or braking at the acceleration limit without one). Not reentrant: the QP",
        " * work space is static. */",
        "int rti_step(rti_memory* m, const casadi_real* p, int phase, casadi_real* u,",
        "             int* iterations);",
        "",
        "#endif",
        "",
    ]
    return "\n".join(lines)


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


_MAKEFILE = """\
# Builds the case runner: make; ./run_case case.csv
CC ?= cc
# -ffp-contract=off: no fused multiply-add, so the step rounds like the Python tracker.
CFLAGS ?= {cflags} -ffp-contract=off
SOURCES = main.c rti_step.c rti_data.c {lib}.c

run_case: $(SOURCES) rti_step.h {lib}.h
\t$(CC) $(CFLAGS) -o $@ $(SOURCES) -lm

run: run_case
\t./run_case case.csv

clean:
\trm -f run_case

.PHONY: run clean
"""


def write_package(tracker: NmpcTracker, out: Path) -> list[Path]:
    """Write the C package of ``tracker``'s RTI step into ``out``; the files written.

    Parameters
    ----------
    tracker
        A tracker with solver 'rti' or 'rti-c' (the same formulation) and qp_solver 'qrqp'.
    out
        An existing, writable directory.
    """
    if not tracker.rti_functions or tracker.settings.qp_solver != "qrqp":
        raise ValueError("the C export needs solver 'rti' or 'rti-c' with qp_solver 'qrqp'")
    generate([tracker.rti_functions[role] for role in ROLES], LIBRARY_NAME, out,
             source_transform(tracker.formulation))
    written = [out / f"{LIBRARY_NAME}.c", out / f"{LIBRARY_NAME}.h"]
    header = header_text(tracker.formulation, tracker.rti_functions, tracker.settings)
    for name, text in (("rti_step.h", header), ("rti_data.c", data_text(tracker.formulation)),
                       ("Makefile", _MAKEFILE.format(cflags=" ".join(DEFAULT_CFLAGS),
                                                     lib=LIBRARY_NAME))):
        (out / name).write_text(text, encoding="utf-8")
        written.append(out / name)
    for name in ("rti_step.c", "main.c"):
        shutil.copyfile(C_DIR / name, out / name)
        written.append(out / name)
    return written


@contextmanager
def record_case(tracker: NmpcTracker) -> Iterator[list[tuple[int, np.ndarray, np.ndarray]]]:
    """Record every step of ``tracker`` while the block runs: (phase index, p, u applied)."""
    rows: list[tuple[int, np.ndarray, np.ndarray]] = []
    pack, step = tracker._pack, tracker.step
    last: list[np.ndarray] = []

    def packing(*args: Any) -> np.ndarray:
        p = pack(*args)
        last[:] = [p.copy()]
        return p

    def stepping(x_meas: Any, ref: Any, phase: str, v_prev: float) -> nmpc.StepResult:
        result = step(x_meas, ref, phase, v_prev)
        rows.append((PHASES.index(phase), last[0], result.u.copy()))
        return result

    tracker._pack, tracker.step = packing, stepping  # type: ignore[method-assign,assignment]
    try:
        yield rows
    finally:
        del tracker._pack, tracker.step  # the class's methods again


def write_case_csv(rows: list[tuple[int, np.ndarray, np.ndarray]], path: Path,
                   n_params: int) -> Path:
    """The case file ``main.c`` reads: phase, p_0..p_{n-1}, v, steer_rate per step."""
    header = ",".join(["phase", *(f"p{i}" for i in range(n_params)), "v", "steer_rate"])
    with path.open("w", encoding="utf-8") as handle:
        handle.write(header + "\n")
        for phase, p, u in rows:
            handle.write(",".join([str(phase), *(repr(float(v)) for v in (*p, *u))]) + "\n")
    return path
