"""C99 source for a model's expressions: SymPy's C99 printer with nlqr's conventions.

The printer makes the same choices as the numba kernels' printer
(:class:`nlqr.model._codegen.KernelPrinter`), so that the C step and the compiled
library evaluate the model with the same operations: integer powers up to
:data:`~nlqr.model._codegen.MAX_INT_POWER` as the same chains of products, integers and
rationals as the same double literals, and common subexpressions shared by the same
``sympy.cse`` call over the same list of entries.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..model._codegen import MAX_INT_POWER, SymbolNames

__all__ = ["CPrinter", "c_matrix_body", "ipow_helpers"]


class CPrinter(SymbolNames, C99CodePrinter):
    """C99 expressions of a model's symbols, each symbol printed as its array entry."""

    _where = "C code generation"

    def __init__(self, names: Mapping[sp.Symbol, str]) -> None:
        super().__init__()
        self._names = dict(names)

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 <= abs(int(exp)) <= MAX_INT_POWER:
            k = abs(int(exp))
            b = self._print(base)
            power = f"({b})" if k == 1 else f"ipow{k}_({b})"
            return power if k == int(exp) else f"(1.0/{power})"
        if exp == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        return f"pow({self._print(base)}, {self._print(exp)})"

    def _print_sign(self, expr: sp.Expr) -> str:
        a = self._print(expr.args[0])
        return f"(({a}) == 0.0 ? 0.0 : copysign(1.0, {a}))"

    def _print_Heaviside(self, expr: sp.Expr) -> str:
        a = self._print(expr.args[0])
        return f"(({a}) > 0.0 ? 1.0 : (({a}) == 0.0 ? 0.5 : 0.0))"


def ipow_helpers(used: str) -> list[str]:
    """Static inline-able helpers ``ipowK_`` for the integer powers that ``used`` calls.

    Each is the same chain of products as the numba kernels' ``_ipowK``: h = v^(K//2)
    by the same rule, then h * h (times v when K is odd). Only the helpers that are
    called (directly or by another helper) are emitted: C warns of unused statics.
    """
    needed: set[int] = set()

    def need(k: int) -> None:
        if k in needed:
            return
        needed.add(k)
        half = k // 2
        if half > 1:
            need(half)

    for k in range(2, MAX_INT_POWER + 1):
        if f"ipow{k}_(" in used:
            need(k)
    lines: list[str] = []
    for k in sorted(needed):
        half, odd = divmod(k, 2)
        h = f"ipow{half}_(v)" if half > 1 else "v"
        lines += [
            f"static double ipow{k}_(double v)",
            "{",
            f"    double h = {h};",
            f"    return h * h{' * v' if odd else ''};",
            "}",
            "",
        ]
    return lines


def c_matrix_body(
    targets: Sequence[tuple[str, sp.Matrix]],
    names: Mapping[sp.Symbol, str],
    *,
    scalars: Sequence[tuple[str, sp.Expr]] = (),
    indent: str = "    ",
) -> list[str]:
    """C statements that write each ``(array_name, matrix)`` entry, row-major.

    The twin of :func:`nlqr.model._codegen.matrix_body`: the same entries in the same
    order through the same ``sympy.cse``, so the temporaries are the same. Arrays are
    flat (``a[i * cols + j]``); each ``(name, expr)`` of ``scalars`` is assigned to a
    local ``double name`` declared by the caller.
    """
    entries: list[tuple[str, sp.Expr]] = []
    for arr, mat in targets:
        rows, cols = mat.shape
        for i in range(rows):
            for j in range(cols):
                entries.append((f"{arr}[{i * cols + j}]", mat[i, j]))
    entries += list(scalars)
    exprs = [e for _, e in entries]
    tmp = sp.numbered_symbols("_t")  # the names of matrix_body's: they set the term order
    subexprs, reduced = sp.cse(exprs, symbols=tmp, optimizations="basic")
    all_names = dict(names)
    lines: list[str] = []
    for sym, e in subexprs:
        printer = CPrinter(all_names)
        c_name = f"{str(sym).lstrip('_')}_"
        lines.append(f"{indent}const double {c_name} = {printer.doprint(e)};")
        all_names[sym] = c_name
    printer = CPrinter(all_names)
    for (lhs, _), e in zip(entries, reduced, strict=True):
        lines.append(f"{indent}{lhs} = {printer.doprint(e)};")
    return lines
