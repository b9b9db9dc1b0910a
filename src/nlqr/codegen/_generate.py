"""Generate one model's SDRE step as portable C99: one ``.c`` and one ``.h`` file.

The model comes from the model layer, the one definition every other path derives from:
A(x) and B(x) from :class:`~nlqr.SymbolicPlant`, Q(x), N(x), R(x) and the weight checks
from :class:`~nlqr.SymbolicCost`, printed in C by the printer of the numba kernels
(:mod:`nlqr.model.printing`). The solver is the template ``sdre_step.c.in``, the
library's compiled SDRE step written in C (see its header comment), specialised by
compile-time sizes: the kernels of the sign iterations (``sized_lu.c.in``,
``sized_sign.c.in``) are emitted once per matrix size they run at (2n, n and the
Lyapunov system's n(n+1)/2), so every loop bound there is a constant.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import version
from ..controllers import Observer
from ..controllers.kernels import WARM_CHORD_STEPS, WARM_NEWTON_STEPS, WARM_TARGET
from ..exceptions import InputError
from ..model import SymbolicCost, SymbolicPlant
from ..model.printing import C, ipow_helpers, matrix_body
from ..riccati.kernels import (
    CHORD_MIN_CONTRACTION,
    CHORD_STEPS,
    CHORD_TARGET,
    DEFAULT_MAX_ITER,
    DEFAULT_RESIDUAL_TOL,
    DEFAULT_TOL,
    KRONECKER_MAX_N,
    NEWTON_STOP,
    sign,
)
from ..simulation import observer_records

__all__ = ["GeneratedC", "generate_c", "write_c"]

MAX_ITER = DEFAULT_MAX_ITER
"""Largest number of sign iterations per solve: the library's
(:data:`nlqr.riccati.kernels.DEFAULT_MAX_ITER`)."""

_CONSTANTS = {
    "@WARM_NEWTON_STEPS@": str(WARM_NEWTON_STEPS),
    "@NEWTON_STOP@": repr(NEWTON_STOP),
    "@REFINE_STEPS@": str(sign.REFINE_STEPS),
    "@BALANCE_SWEEPS@": str(sign.BALANCE_SWEEPS),
    "@BALANCE_MIN_RATIO@": repr(sign.BALANCE_MIN_RATIO),
    "@SCHULZ_SWITCH@": repr(sign.SCHULZ_SWITCH),
    "@SCHULZ_RADIUS@": repr(sign.SCHULZ_RADIUS),
    "@SYMMETRY_RTOL@": repr(sign.SYMMETRY_RTOL),
}
"""The library's constants the C step's template (``sdre_step.c.in``) is compiled with:
each written once, in :mod:`nlqr.riccati` or :mod:`nlqr.controllers`."""

FULL_UNROLL_MAX = 10
"""Largest kernel size whose loop nests are unrolled whole (innermost loops always are):
at 2n = 8 that made the quarter car's cold step 1.4x faster, and at 10 (its Lyapunov
system, n(n+1)/2) the warm step 1.2x (19 % fewer instructions, 8.7 KB more code); at
2n = 16 it made the code 17 times larger (470 KB) and took 40 s to compile."""

_NAME = re.compile(r"^[a-z][a-z0-9_]{0,39}$")


@dataclass(frozen=True, slots=True, kw_only=True)
class GeneratedC:
    """The generated C step of one model.

    Parameters
    ----------
    name : str
        Model name; the functions are ``nlqr_<name>_init``, ``_reset``, ``_step``.
    header, source : str
        The text of ``nlqr_<name>.h`` and ``nlqr_<name>.c``.
    n_states, n_inputs : int
        n and m.
    n_sensors, substeps : int
        p and the filter's RK4 steps per sample, with an observer (``nlqr_<name>_observe``);
        0 without.
    reading_rows : int
        Rows of p readings ``nlqr_<name>_observe`` takes a sample: 4 substeps (the RK4
        stages) or 1 (an observer with ``readings="held"``); 0 without an observer.
    state_bytes : int
        ``sizeof(nlqr_<name>_state)``: all the step's memory (parameters, the warm
        start's history and the work arrays), checked at compile time.
    plant_params, cost_params : tuple of str
        The parameter names, in the order of ``state.pp`` and ``state.cp``.
    """

    name: str
    header: str
    source: str
    n_states: int
    n_inputs: int
    n_sensors: int
    substeps: int
    reading_rows: int
    state_bytes: int
    offsets: dict[str, int]
    plant_params: tuple[str, ...]
    cost_params: tuple[str, ...]

    @property
    def prefix(self) -> str:
        """``nlqr_<name>``: the file stem and the prefix of every public symbol."""
        return f"nlqr_{self.name}"


def _solver_fields(prefix: str, n: int, m: int, what: str) -> list[tuple[str, int, str]]:
    """The fields of one instance of the CARE solver (``care.c.in``): its matrices, its
    solution and R's factors, for ``m`` inputs, named ``prefix + name``."""
    fields = [
        ("a", n * n, "A"),
        ("b", n * m, "B"),
        ("q", n * n, "Q"),
        ("nm", n * m, "N"),
        ("r", m * m, "R"),
        ("p", n * n, "P, then the warm start's guess"),
        ("k", m * n, "K = R^-1 (B'P + N')"),
        ("rinv", m * m, "R^-1"),
        ("lr", m * m, "Cholesky factor of R"),
        ("brinv", n * m, "B R^-1"),
        ("rinv_nt", m * n, "R^-1 N'"),
        ("btp", m * n, "B'P + N'"),
    ]
    nk = n * (n + 1) // 2 if n <= KRONECKER_MAX_N else 1
    fields.append(("wchord", nk * nk, "LU factors of a recent closed loop's Kronecker matrix"))
    return [(prefix + name, size, f"{what}: {doc}") for name, size, doc in fields]


def _solver_ints(prefix: str, n: int, what: str) -> list[tuple[str, int, str]]:
    """The int fields of one instance of the CARE solver."""
    nk = n * (n + 1) // 2 if n <= KRONECKER_MAX_N else 1
    fields = [
        ("wchord_piv", nk, "their pivots"),
        ("wchord_fresh", 1, "1 while wchord holds a factorization"),
        ("cert_counts", 5, "closed-loop certificates by kind: 0 failed, 1 Y kept, 2 P, "
         "3 Y factored, 4 sign iteration"),
    ]  # fmt: skip
    return [(prefix + name, size, f"{what}: {doc}") for name, size, doc in fields]


def _layout(
    n: int, m: int, np_alloc: int, nc_alloc: int, p: int = 0
) -> tuple[list[str], int, dict[str, int]]:
    """The state struct's fields (doubles first, then ints), its size in bytes and the
    byte offset of each field; with ``p`` > 0 sensors, the filter's too."""
    nk = n * (n + 1) // 2 if n <= KRONECKER_MAX_N else 1
    lyap = 2 if n <= KRONECKER_MAX_N else 6
    nn = n * n
    doubles = [
        ("pp", np_alloc, "plant parameters (init sets the model's values)"),
        ("cp", nc_alloc, "cost parameters (init sets the model's values)"),
        ("p_old", nn, "P one sample back"),
        ("p_older", nn, "P two samples back"),
        ("k_last", m * n, "the last good gain K"),
        *_solver_fields("", n, m, "the SDRE's CARE at x"),
        ("acl", nn, "A - BK"),
        ("z", 4 * nn, "the sign iterate (2n, 2n)"),
        ("zinv", 4 * nn, "its inverse"),
        ("lu", 4 * nn, "its LU factors"),
        ("mls", 2 * nn, "least-squares matrix (2n, n)"),
        ("yls", 2 * nn, "least-squares right-hand side (2n, n)"),
        ("tau", n, "Householder scalars"),
        ("at", nn, "A~"),
        ("qt", nn, "Q~"),
        ("g", nn, "G = B R^-1 B'"),
        ("t", 3 * nn, "A~'P, GP and the residual matrix"),
        ("lyap", lyap * nn, "the Newton-Kleinman step and its Lyapunov solve"),
        ("small", 3 * nn, "the closed-loop sign iteration"),
        ("kron", nk * nk, "the Lyapunov equation as a linear system"),
        ("kvec", nk, "its right-hand side"),
        ("dscale", n, "symplectic balancing D"),
    ]
    if p:  # the dual CARE: A = A_z' = (T^-1 A(x^) T)', B = C_z' = (C T)', Q = W_z, N = 0, R = V
        doubles += [
            ("xhat", n, "the filter's estimate x^ (init and reset set the design's)"),
            ("gain", n * p, "the filter's gain L (n, p)"),
            *_solver_fields("d_", n, p, "the filter's dual CARE"),
            ("chord", nk * nk, "the chord steps' Lyapunov operator, LU factors"),
            ("oa", nn, "A at a filter stage"),
            ("ob", n * m, "B at a filter stage"),
            ("ostage", 5 * n, "the filter's RK4 stages and stage state"),
            ("uf", m, "the input the filter integrates, clip(u, u_lo, u_hi)"),
            ("innov", p, "the innovation at a stage"),
        ]
    ints = [
        ("piv", 2 * n, "pivots at size 2n"),
        ("npiv", n, "pivots at size n"),
        ("kpiv", nk, "pivots of the linear system"),
        ("warm", 1, "1: warm start (init sets it); 0: a cold sign solve at every sample"),
        ("streak", 1, "consecutive samples solved"),
        ("have_last", 1, "1 once a gain has been found"),
        *_solver_ints("", n, "the SDRE's CARE"),
    ]
    if p:
        ints += [
            ("chord_piv", nk, "the chord operator's pivots"),
            ("chord_fresh", 1, "1 while chord holds a factorization"),
            ("solved", 1, "1 when the last sample's dual CARE was solved (d_p holds it)"),
            *_solver_ints("d_", n, "the filter's dual CARE"),
        ]
    lines = []
    offsets: dict[str, int] = {}
    at = 0
    for fname, size, doc in doubles:
        lines.append(f"    double {fname}[{size}]; /* {doc} */")
        offsets[fname] = at
        at += 8 * size
    for fname, size, doc in ints:
        dim = f"[{size}]" if size > 1 or fname.endswith("piv") else ""
        lines.append(f"    int {fname}{dim}; /* {doc} */")
        offsets[fname] = at
        at += 4 * size
    at += (-at) % 8  # the struct's alignment is a double's
    return lines, at, offsets


def _model_functions(plant: SymbolicPlant, cost: SymbolicCost) -> str:
    """The C functions ``sdc_`` and ``weights_`` of the model."""
    names = plant.symbol_names()
    names.update({s: f"c[{i}]" for i, s in enumerate(cost.param_symbols)})
    sdc = matrix_body([("a", plant.A_symbolic), ("b", plant.B_symbolic)], names, language=C)
    Q, N, R = cost.care_weights_symbolic
    weights = list(cost.weights_symbolic.values())
    wt = [(f"wt{i}", w) for i, w in enumerate(weights)]
    body = matrix_body([("q", Q), ("nm", N), ("r", R)], names, language=C, scalars=wt)
    lines = ipow_helpers(C, "\n".join(sdc + body))
    lines += [
        "static void sdc_(const double *x, const double *p, double *a, double *b)",
        "{",
        "    (void)x;",
        "    (void)p;",
        *sdc,
        "}",
        "",
        "/* Q(x), N(x), R(x); 0, or i + 1 when the weight of output i is negative or not",
        " * finite */",
        "static int weights_(const double *x, const double *p, const double *c, double *q,",
        "                    double *nm, double *r)",
        "{",
        "    (void)x;",
        "    (void)p;",
        "    (void)c;",
    ]
    if wt:
        lines.append("    double " + ", ".join(name for name, _ in wt) + ";")
    lines += body
    for i in range(len(wt)):
        lines += [
            f"    if (!(wt{i} >= 0.0) || !isfinite(wt{i})) {{",
            f"        return {i + 1};",
            "    }",
        ]
    lines += ["    return 0;", "}", "", *_params_check(plant, cost)]
    return "\n".join(lines)


def _domain_test(symbol: Any, value: str) -> str:
    """The C test that ``value`` is in the symbol's declared domain: finite, and > 0 or
    >= 0 where SymPy's assumptions declare it positive or nonnegative."""
    if symbol.is_positive:
        return f"(isfinite({value}) && {value} > 0.0)"
    if symbol.is_nonnegative:
        return f"(isfinite({value}) && {value} >= 0.0)"
    return f"isfinite({value})"


def _params_check(plant: SymbolicPlant, cost: SymbolicCost) -> list[str]:
    """The C function ``params_fault_``: 0 when every plant and cost parameter is
    finite and in its symbol's declared domain; else PARAM_FAULT_PLANT + i or
    PARAM_FAULT_COST + i for the first bad parameter i."""
    lines = [
        "/* 0, or the detail code of the first plant (PARAM_FAULT_PLANT + i) or cost",
        " * (PARAM_FAULT_COST + i) parameter that is not finite or outside its declared",
        " * domain (> 0 for a positive symbol, >= 0 for a nonnegative one) */",
        "static int params_fault_(const double *p, const double *c)",
        "{",
        "    (void)p;",
        "    (void)c;",
    ]
    for array, base, symbols in (("p", "PARAM_FAULT_PLANT", plant.param_symbols),
                                 ("c", "PARAM_FAULT_COST", cost.param_symbols)):  # fmt: skip
        for i, sym in enumerate(symbols):
            lines += [
                f"    if (!{_domain_test(sym, f'{array}[{i}]')}) {{ /* {sym} */",
                f"        return {base} + {i};",
                "    }",
            ]
    lines += ["    return 0;", "}"]
    return lines


def _c_array(values: Any) -> str:
    """A C initializer list of doubles (infinities as HUGE_VAL)."""
    flat = [float(v) for v in np.ravel(values)] or [0.0]
    text = ("HUGE_VAL" if v == np.inf else "-HUGE_VAL" if v == -np.inf else repr(v) for v in flat)
    return "{" + ", ".join(text) + "}"


def _care_solver(template: str, field_prefix: str, suffix: str, inputs: str) -> str:
    """One instance of the CARE solver template: its matrices are the state's fields
    ``field_prefix + name``, its functions ``name + suffix``, its input count ``inputs``."""
    return template.replace("@F@", field_prefix).replace("@CS@", suffix).replace("@M@", inputs)


def _observer_source(
    template: str,
    care: str,
    plant: SymbolicPlant,
    observer: Observer,
    control_rate: float,
    substeps: int,
) -> str:
    """The filter's C (``observer.c.in``): the dual CARE's solver instance and the
    design's constants, as :meth:`nlqr.Observer.records` computes them for the loop."""
    rec, _ = observer_records(observer, plant.kernel_plant(), 1, control_rate, substeps)
    subs = {
        "@DUAL_SOLVER@": _care_solver(care, "d_", "_dual_", "P_"),
        "@OBS_SDRE@": "1" if observer.gain == "sdre" else "0",
        "@OBS_HELD@": "1" if observer.readings == "held" else "0",
        "@CHORD_STEPS@": str(CHORD_STEPS),
        "@CHORD_TARGET@": repr(CHORD_TARGET),
        "@CHORD_MIN_CONTRACTION@": repr(CHORD_MIN_CONTRACTION),
        "@OBS_H@": repr(1.0 / (control_rate * substeps)),  # the loop's h (_grid)
        "@OBS_MA@": _c_array(rec.ma),
        "@OBS_MX@": _c_array(rec.mx),
        "@OBS_W@": _c_array(rec.w),
        "@OBS_V@": _c_array(rec.v),
        "@OBS_T@": _c_array(rec.t),
        "@OBS_TINV@": _c_array(rec.tinv),
        "@OBS_ULO@": _c_array(rec.u_lo),
        "@OBS_UHI@": _c_array(rec.u_hi),
        "@OBS_GAIN0@": _c_array(rec.gain),
        "@OBS_XHAT0@": _c_array(rec.xhat0),
    }
    for key, value in subs.items():
        template = template.replace(key, value)
    return template


def generate_c(
    cost: SymbolicCost,
    *,
    name: str,
    observer: Observer | None = None,
    control_rate: float | None = None,
    substeps: int = 1,
) -> GeneratedC:
    """The C99 SDRE step of ``cost`` and its plant (``cost.plant``), as text.

    Parameters
    ----------
    cost : SymbolicCost
        The cost, bound to its :class:`~nlqr.SymbolicPlant`; the parameter values of
        both become the defaults that ``nlqr_<name>_init`` writes into the state.
    name : str
        Model name: lower case letters, digits and ``_``, starting with a letter, at
        most 40 characters.
    observer : Observer, optional
        Output feedback: also generate the filter, ``nlqr_<name>_observe``, as
        :func:`nlqr.simulate` runs it with this observer (the dual CARE at the
        estimate at every sample, or the fixed gain, and the filter's RK4 steps). Its
        sensor noise and bias are the simulation's, not the code's: the code reads y.
    control_rate : float, optional
        The sample rate, Hz; required with ``observer``.
    substeps : int
        The filter's RK4 steps per sample (``simulate``'s ``substeps``).

    Returns
    -------
    GeneratedC

    Raises
    ------
    nlqr.InputError
        A cost that is not a SymbolicCost, a plant that is not a SymbolicPlant, a bad
        ``name``, an observer without a positive ``control_rate``, a bad ``substeps``,
        or a filter the observer refuses (:meth:`nlqr.Observer.records`).

    Examples
    --------
    >>> from nlqr.plants import quarter_car_cost_definition
    >>> code = generate_c(quarter_car_cost_definition(), name="quarter_car")
    >>> code.prefix, code.n_states, code.n_inputs
    ('nlqr_quarter_car', 4, 1)
    >>> "int nlqr_quarter_car_step(" in code.header
    True
    """
    if not isinstance(cost, SymbolicCost):
        raise InputError(
            f"cost: expected a SymbolicCost (C is generated from the symbolic model), "
            f"found {type(cost).__name__}"
        )
    plant = cost.plant
    if not isinstance(plant, SymbolicPlant):
        raise InputError(f"cost.plant: expected a SymbolicPlant, found {type(plant).__name__}")
    if not (isinstance(name, str) and _NAME.match(name)):
        raise InputError(
            "name: expected lower-case letters, digits and '_', starting with a letter, "
            f"at most 40 characters, found {name!r}"
        )
    if observer is not None and not isinstance(observer, Observer):
        raise InputError(f"observer: expected an nlqr.Observer, found {type(observer).__name__}")
    if observer is not None and not (
        isinstance(control_rate, int | float) and math.isfinite(control_rate) and control_rate > 0
    ):
        raise InputError(
            f"control_rate: expected a rate > 0 Hz with an observer, found {control_rate!r}"
        )
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise InputError(f"substeps: expected a positive integer, found {substeps!r}")
    n, m = plant.n_states, plant.n_inputs
    p = 0 if observer is None else observer.p
    rows = 0 if observer is None else 1 if observer.readings == "held" else 4 * substeps
    pvals = [float(v) for v in plant.param_values]
    cvals = [float(v) for v in cost.param_values]
    np_alloc, nc_alloc = max(len(pvals), 1), max(len(cvals), 1)
    fields, size, offsets = _layout(n, m, np_alloc, nc_alloc, p)
    nk = n * (n + 1) // 2 if n <= KRONECKER_MAX_N else 1
    prefix = f"nlqr_{name}"
    upper = prefix.upper()
    subs = {
        "@PREFIX@": prefix,
        "@UPPER@": upper,
        "@MODEL@": name,
        "@VERSION@": version.__version__,
        **_CONSTANTS,
    }
    header = _header(plant, cost, prefix, upper, fields=fields, size=size, nk=nk, p=p,
                     substeps=substeps, rows=rows)  # fmt: skip
    templates = resources.files("nlqr.codegen")
    source = templates.joinpath("sdre_step.c.in").read_text()
    care = templates.joinpath("care.c.in").read_text()
    sized_lu = templates.joinpath("sized_lu.c.in").read_text()
    sized_sign = templates.joinpath("sized_sign.c.in").read_text()
    blocks = [(sized_lu, "N2_", "2n", 2 * n), (sized_lu, "N_", "n", n)]
    if n <= KRONECKER_MAX_N:
        blocks.append((sized_lu, "NK_", "nk", nk))
    blocks += [(sized_sign, "N2_", "2n", 2 * n), (sized_sign, "N_", "n", n)]
    sized = "\n".join(
        t.replace("@S@", size_)
        .replace("@SFX@", sfx)
        .replace("UNROLL_OUTER_ ", "UNROLL_ " if value <= FULL_UNROLL_MAX else "")
        for t, size_, sfx, value in blocks
    )
    filter_c = ""
    if observer is not None:
        assert control_rate is not None  # checked above
        filter_c = _observer_source(
            templates.joinpath("observer.c.in").read_text(), care, plant, observer,
            float(control_rate), substeps,
        )  # fmt: skip
    source = source.replace("@SIZED_KERNELS@", sized)
    source = source.replace("@CARE_SOLVER@", _care_solver(care, "", "_", "M_"))
    source = source.replace("@OBSERVER@", filter_c)
    source = source.replace("@MODEL_FUNCTIONS@", _model_functions(plant, cost))
    source = source.replace("@WARM_CHORD_STEPS@", str(WARM_CHORD_STEPS))
    source = source.replace("@WARM_TARGET@", repr(WARM_TARGET))
    source = source.replace("@CHORD_MIN_CONTRACTION@", repr(CHORD_MIN_CONTRACTION))
    source = source.replace("@PLANT_PARAMS@", _c_array(pvals))
    source = source.replace("@COST_PARAMS@", _c_array(cvals))
    for key, value in subs.items():
        source = source.replace(key, value)
        header = header.replace(key, value)
    return GeneratedC(
        name=name,
        header=header,
        source=source,
        n_states=n,
        n_inputs=m,
        n_sensors=p,
        substeps=substeps if observer is not None else 0,
        reading_rows=rows,
        state_bytes=size,
        offsets=offsets,
        plant_params=plant.param_names,
        cost_params=cost.param_names,
    )


def _header(
    plant: SymbolicPlant,
    cost: SymbolicCost,
    prefix: str,
    upper: str,
    *,
    fields: list[str],
    size: int,
    nk: int,
    p: int,
    substeps: int,
    rows: int,
) -> str:
    n, m = plant.n_states, plant.n_inputs
    states = ", ".join(str(s) for s in plant.states)
    inputs = ", ".join(str(s) for s in plant.inputs)
    pnames = ", ".join(plant.param_names) or "none"
    cnames = ", ".join(cost.param_names) or "none"
    filter_doc, filter_defs, filter_proto = "", "", ""
    if rows == 1:
        reading_doc = (
            f"y holds the {p} sensor readings taken\n * once, at the sample instant "
            '(the observer\'s readings="held"), held over the sample.'
        )
    else:
        reading_doc = (
            f"y holds the {p} sensor readings at\n * the four stages of each RK4 step "
            "(times t, t + h/2, t + h/2, t + h; 4 * SUBSTEPS rows of P)."
        )
    if p:
        filter_doc = f"""
 * Output feedback: the filter's estimate is state.xhat (init and reset set the
 * design's first estimate). At every sample call {prefix}_step(&s, s.xhat, u, &diag),
 * apply u, and when the sample is over {prefix}_observe(&s, u, y, &diag): the dual CARE
 * at the estimate (its gain state.gain, L (n, p)), then {upper}_SUBSTEPS RK4 steps of
 * the filter over the sample. {reading_doc} Returns {upper}_OK, or
 * the dual CARE's status when it had no usable solution (the last gain is kept and
 * diag.fallback = 1).
 *"""
        filter_defs = f"""#define {upper}_P {p}
#define {upper}_SUBSTEPS {substeps}
#define {upper}_READINGS {rows}
"""
        filter_proto = f"""int {prefix}_observe({prefix}_state *state, const double u[{upper}_M],
                     const double y[{upper}_READINGS * {upper}_P], {prefix}_diag *diag_out);
"""
    return f"""/* {prefix}.h: the SDRE step of the model "@MODEL@", generated by nlqr @VERSION@.
 * Do not edit: regenerate with `nlqr codegen`.
 *
 * x = ({states}), u = ({inputs}).
 * Plant parameters state.pp = ({pnames}); cost parameters state.cp = ({cnames}).
 *
 * Use: {prefix}_state s; {prefix}_init(&s); then at every sample
 * {prefix}_step(&s, x, u, &diag) (diag may be NULL). {prefix}_reset(&s) forgets the
 * warm start's history and the held gain (a new run), keeping the parameters.
 * Returns {upper}_OK, or the CARE's status when this sample had no usable solution
 * (then u = -K x with the last good gain K, zero before the first, and diag.fallback
 * = 1). The faults, checked in this order before the CARE is solved:
 *   {upper}_INVALID_INPUT with diag.detail = {upper}_PARAM_FAULT_PLANT + i (or
 *     {upper}_PARAM_FAULT_COST + i): the plant (cost) parameter state.pp[i]
 *     (state.cp[i]) is not finite, or not > 0 (>= 0) where its symbol is declared
 *     positive (nonnegative); the step checks the parameters at every call;
 *   {upper}_WEIGHT_FAULT (diag.detail - 1 is the output whose weight is negative or
 *     not finite);
 *   {upper}_INVALID_INPUT for non-finite matrices or R(x) not positive definite
 *     (diag.detail: 1 A, 2 B, 3 Q, 4 R, 5 N non-finite, 6 Q, 7 R asymmetric, 8 R not
 *     positive definite), or {upper}_STATE_FAULT (9) when they are finite but x is
 *     not.
 * The CARE's own statuses: {upper}_NOT_CONVERGED (no convergence, or the residual
 * check failed), {upper}_NO_STABILIZING (no stabilizing solution, or A - BK not
 * certified Hurwitz), {upper}_SINGULAR (a sign iterate was singular: the Hamiltonian
 * has eigenvalues on or near the imaginary axis). A cost whose weights are valid but
 * leave the problem singular gives SINGULAR, not INVALID_INPUT: the quarter car's
 * r = 0 (which nlqr.sdw_cost refuses) still has R(x) = r + q_a/m1^2 > 0, and its
 * Hamiltonian is singular.
 *{filter_doc}
 * Memory: everything is in {prefix}_state, {upper}_STATE_BYTES bytes; no heap, no
 * static data but the parameter defaults; only <math.h>. The worst case is bounded:
 * at most {upper}_MAX_ITER sign iterations per solve (two solves a sample at most:
 * the warm start's {WARM_CHORD_STEPS} chord steps, above 7 states 3 Newton-Kleinman
 * steps, then the cold solve's 4 refinement steps), and a closed-loop certificate
 * after each (a Lyapunov function by Cholesky, else one more sign iteration).
 */
#ifndef {upper}_H
#define {upper}_H

#define {upper}_N {n}
#define {upper}_M {m}
#define {upper}_NK {nk}
#define {upper}_NP_ALLOC {max(len(plant.param_names), 1)}
#define {upper}_NC_ALLOC {max(len(cost.param_names), 1)}
#define {upper}_MAX_ITER {MAX_ITER}
#define {upper}_TOL {DEFAULT_TOL!r}
#define {upper}_RES_TOL {DEFAULT_RESIDUAL_TOL!r}
#define {upper}_STATE_BYTES {size}
{filter_defs}
#define {upper}_OK 0
#define {upper}_NOT_CONVERGED 1
#define {upper}_NO_STABILIZING 2
#define {upper}_SINGULAR 3
#define {upper}_INVALID_INPUT 4
#define {upper}_WEIGHT_FAULT 5

#define {upper}_STATE_FAULT 9
#define {upper}_PARAM_FAULT_PLANT 100
#define {upper}_PARAM_FAULT_COST 200

typedef struct {{
{chr(10).join(fields)}
}} {prefix}_state;

typedef struct {{
    double residual; /* relative CARE residual of this sample's solution */
    int status;      /* as returned */
    int detail;      /* the fault's code (INVALID_INPUT, WEIGHT_FAULT) */
    int iterations;  /* sign iterations, or Newton steps when warm */
    int warm;        /* 1 when the warm start was accepted */
    int fallback;    /* 1 when u used the held gain */
}} {prefix}_diag;

void {prefix}_init({prefix}_state *state);
void {prefix}_reset({prefix}_state *state);
int {prefix}_step({prefix}_state *state, const double x[{upper}_N], double u_out[{upper}_M],
                  {prefix}_diag *diag_out);
unsigned long {prefix}_state_size(void);
{filter_proto}
#endif
"""


def write_c(code: GeneratedC, out: Path) -> tuple[Path, Path]:
    """Write ``nlqr_<name>.h`` and ``nlqr_<name>.c`` into the directory ``out``.

    Returns the two paths (header, source). The directory is created if needed.
    """
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"out: cannot create the directory {str(out)!r} ({exc})") from exc
    h = out / f"{code.prefix}.h"
    c = out / f"{code.prefix}.c"
    h.write_text(code.header)
    c.write_text(code.source)
    return h, c
