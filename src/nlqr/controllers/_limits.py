"""The constraint layer on the SDRE control: its options and the records of a run.

The bounds are the cost's (:attr:`nlqr.SymbolicCost.bounds`); :class:`ConstraintLayer`
says how the layer keeps them (:mod:`nlqr.controllers._limit_kernel`: a backup-
trajectory safety filter) and in which order it gives them up where they cannot all
hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import numpy as np
import sympy as sp

from ..exceptions import InputError, RiccatiError
from ..integrate import RK4_WORK_ROWS
from ..model import KernelCost, KernelPlant, SymbolicCost
from ..riccati import lqr
from ._limit_kernel import LimitRecords, stage_extremes

__all__ = ["ConstraintLayer", "LimitPlan", "no_limits"]


class LimitPlan(NamedTuple):
    """The layer of one run: its compiled ``records``, the bound name of each of their
    rows (``names``) and the bounds on inputs (``inputs``: name, input index and the
    output's gain on it), the cost's ``bounds`` and the plant's parameter values
    ``params``, which the rollout's kernels read."""

    records: LimitRecords
    names: tuple[str, ...]
    inputs: tuple[tuple[str, int, float], ...]
    bounds: dict[str, tuple[float, float]]
    params: np.ndarray

    def extremes(self, kern: Any, xs: np.ndarray, us: np.ndarray, w_half: np.ndarray,
                 h: float) -> dict[str, tuple[float, float]]:  # fmt: skip
        """The smallest and largest value of each bounded output over every RK4 stage
        of a run's states ``xs`` and inputs ``us`` (:func:`stage_extremes`)."""
        lim = self.records
        stage_extremes(kern, self.params, lim, xs, us, w_half, h)
        out: dict[str, tuple[float, float]] = {}
        pairs = [(name, float(lo), float(hi))
                 for name, lo, hi in zip(self.names, lim.zlo, lim.zhi, strict=True)]  # fmt: skip
        pairs += [(name, float(np.min(g * us[:, i])), float(np.max(g * us[:, i])))
                  for name, i, g in self.inputs]  # fmt: skip
        for name, lo, hi in pairs:
            old = out.get(name, (math.inf, -math.inf))
            out[name] = (min(old[0], lo), max(old[1], hi))
        return out


@dataclass(frozen=True, slots=True, kw_only=True)
class ConstraintLayer:
    """Hard bounds on the SDRE control, kept by a backup-trajectory safety filter.

    ``SDREController(plant, cost, constraints=ConstraintLayer())`` keeps the bounds of
    ``cost`` (:attr:`nlqr.SymbolicCost.bounds`). At each sample the SDRE input is
    checked by a rollout of the plant's own dynamics f over ``horizon`` s: the input held for one
    sample, then the backup law u_b = clip(-K_b x). Where that rollout crosses a bound,
    the input is blended towards u_b(x), by the least amount that makes it safe
    (:mod:`nlqr.controllers._limit_kernel`, which states what this proves). Bounds on
    an input clip it; bounds on other outputs need outputs affine in (x, u), such as
    the quarter car's rattlespace and tyre load.

    Parameters
    ----------
    horizon : float
        The rollout's length, s (> 0; default 0.1 s: the quarter car's travel peaks
        within 0.1 s of a bump's start, and on the realistic car's 11 cm bump 0.08 s
        lets the bound go; docs/bounds.md).
    priority : tuple of str, optional
        The bound names, most important first: where not all can be kept, the last is
        given up first. Default: the order of the cost's bounds. Bounds on an input are
        never given up (the plant's actuator clips them anyway).
    backup_weight : float
        The backup law K_b is the LQR gain at the origin that weights the bounded
        outputs alone (those still kept, at each level of ``priority``), by Bryson's
        rule (1 / bound^2) times ``backup_weight``, against the inputs by Bryson's
        rule on their bounds: larger values hold the bounds harder, up to where the
        actuator's limit and lag make the law overshoot (> 0; default 100, which on
        its own keeps the realistic quarter car's travel on the 11 cm bump to 54 mm).
    substeps : int
        RK4 steps of the rollout over its first sample, where the candidate input is
        held (default 1).
    step : float, optional
        The rollout's RK4 step after the first sample, s, with the backup input held
        over each (default 0.002 s, whatever the sample rate; None: the sample period).
        The rollout's cost is proportional to horizon / step. With ``step=None`` and a
        run of one RK4 step a sample (``simulate(..., substeps=1)``) the rollout steps
        as the run does: the setting in which the layer's guarantee is exact
        (:mod:`nlqr.controllers._limit_kernel`).
    margin : float
        The rollout keeps each bound tightened by this fraction of it (default 0.02):
        room for what the rollout's step does not see (the plant's run takes finer
        steps, with the disturbance between samples). On the realistic quarter car, a
        2 ms step with a 2 % margin keeps the travel bound where a 1 ms step with 1 %
        did, at two thirds of the cost (docs/bounds.md).
    disturbance : {"held", "extrapolated"}
        Without a road preview, the disturbance the rollout assumes: the current one,
        held (default), or its last rate of change, extrapolated (which sees a bump
        earlier, but takes the rate of a rough road for a trend: on ISO 8608 roads it
        changes far more samples than it must; docs/bounds.md). With a preview, the
        previewed disturbance.
    iterations : int
        The root search's limit (default 30).
    tol : float
        The search stops at a margin within ``tol`` of the bound, in units of the bound
        (default 1e-9).

    Raises
    ------
    nlqr.InputError
        For a value out of range, naming it.
    """

    horizon: float = 0.1
    priority: tuple[str, ...] | None = None
    backup_weight: float = 100.0
    substeps: int = 1
    step: float | None = 0.002
    margin: float = 0.02
    disturbance: Literal["held", "extrapolated"] = "held"
    iterations: int = 30
    tol: float = 1e-9

    def __post_init__(self) -> None:
        for name in ("horizon", "backup_weight", "tol"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"{name}: expected a number > 0, found {value!r}")
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name}: expected a finite number > 0, found {value!r}")
        if self.step is not None and not (
            isinstance(self.step, int | float) and not isinstance(self.step, bool)
            and math.isfinite(self.step) and 0 < self.step <= self.horizon
        ):  # fmt: skip
            raise InputError(
                f"step: expected None or a time in (0, horizon = {self.horizon:g}] s, "
                f"found {self.step!r}"
            )
        if self.disturbance not in ("held", "extrapolated"):
            raise InputError(
                f"disturbance: expected 'held' or 'extrapolated', found {self.disturbance!r}"
            )
        if isinstance(self.margin, bool) or not (
            isinstance(self.margin, int | float) and 0 <= self.margin < 1
        ):
            raise InputError(f"margin: expected a fraction in [0, 1), found {self.margin!r}")
        for name in ("substeps", "iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"{name}: expected a positive integer, found {value!r}")
        if self.priority is not None:
            if isinstance(self.priority, str) or not all(isinstance(p, str) for p in self.priority):
                raise InputError(
                    f"priority: expected a tuple of bound names, found {self.priority!r}"
                )
            object.__setattr__(self, "priority", tuple(self.priority))

    def plan(self, plant: KernelPlant, cost: KernelCost, period: float) -> LimitPlan:
        """The layer's plan for a run of ``plant`` with ``cost``'s bounds, sampled
        every ``period`` s.

        Raises
        ------
        nlqr.InputError
            A cost that is not a SymbolicCost or has no bounds, a bounded output that
            is not affine in (x, u), a priority that does not name the bounds, or a
            backup law that the origin's LQ problem cannot give.
        """
        if not isinstance(cost, SymbolicCost):
            raise InputError(
                f"constraints: expected the bounds of a SymbolicCost, found a {type(cost).__name__}"
            )
        n, m, q = plant.n_states, plant.n_inputs, plant.n_disturbances
        rows = _affine_rows(cost, plant)
        if not cost.bounds:
            raise InputError(
                "constraints: the cost has no bounds (give them with cost.with_bounds(...) "
                "or the cost's bounds= argument)"
            )
        order = self._order(cost.bounds)
        u_lo, u_hi = np.full(m, -np.inf), np.full(m, np.inf)
        kept: list[tuple[int, np.ndarray, np.ndarray, float, float, str]] = []
        inputs: list[tuple[str, int, float]] = []
        for name, (lo, hi) in cost.bounds.items():
            for c_row, d_row in rows[name]:
                on = np.flatnonzero(d_row)
                if not c_row.any() and on.size == 1:  # a bound on one input
                    i, g = int(on[0]), float(d_row[on[0]])
                    a, b = sorted((lo / g, hi / g))
                    u_lo[i], u_hi[i] = max(u_lo[i], a), min(u_hi[i], b)
                    inputs.append((name, i, g))
                    continue
                kept.append((order.index(name), c_row, d_row, lo, hi, name))
        kept.sort(key=lambda row: row[0])
        ranks = sorted({row[0] for row in kept})
        nb = len(kept)
        c = np.array([row[1] for row in kept]).reshape(nb, n)
        d = np.array([row[2] for row in kept]).reshape(nb, m)
        lower = np.array([row[3] for row in kept]) * (1.0 - self.margin)
        upper = np.array([row[4] for row in kept]) * (1.0 - self.margin)
        scale = np.array([max(abs(e) for e in (lo, hi) if math.isfinite(e)) for lo, hi in
                          zip(lower, upper, strict=True)])  # fmt: skip
        step = period if self.step is None else self.step
        steps = max(1, int(round((self.horizon - period) / step)))
        kept_rank = np.array([ranks.index(row[0]) for row in kept], dtype=np.int64)
        records = LimitRecords(
            active=True,
            c=np.ascontiguousarray(c),
            d=np.ascontiguousarray(d),
            lower=lower,
            upper=upper,
            scale=scale,
            rank=kept_rank,
            levels=len(ranks),
            u_lo=u_lo,
            u_hi=u_hi,
            backup=np.ascontiguousarray(
                [
                    self._backup(
                        plant,
                        cost,
                        c[kept_rank <= r],
                        d[kept_rank <= r],
                        lower[kept_rank <= r],
                        upper[kept_rank <= r],
                        u_lo,
                        u_hi,
                    )
                    for r in range(len(ranks))
                ]
            ).reshape(len(ranks), m, n),
            horizon=steps,
            substeps=self.substeps,
            h=step,
            period=period,
            extrapolate=self.disturbance == "extrapolated",
            iterations=self.iterations,
            tol=self.tol,
            **_scratch(n, m, q, nb),
        )
        return LimitPlan(records, tuple(row[5] for row in kept), tuple(inputs), cost.bounds,
                         plant.param_values)  # fmt: skip

    def _order(self, bounds: dict[str, tuple[float, float]]) -> list[str]:
        """The bound names, most important first."""
        if self.priority is None:
            return list(bounds)
        unknown = [p for p in self.priority if p not in bounds]
        if unknown or len(set(self.priority)) != len(self.priority):
            raise InputError(
                f"priority: expected distinct names of the cost's bounds "
                f"({', '.join(bounds)}), found {self.priority!r}"
            )
        return [*self.priority, *(b for b in bounds if b not in self.priority)]

    def _backup(self, plant: KernelPlant, cost: KernelCost, c: np.ndarray, d: np.ndarray,
                lower: np.ndarray, upper: np.ndarray, u_lo: np.ndarray,
                u_hi: np.ndarray) -> np.ndarray:  # fmt: skip
        """K_b: the LQR gain at the origin of the bounded outputs alone, each weighted
        by Bryson's rule (1 / bound^2) times ``backup_weight``, with the inputs weighted
        by Bryson's rule on their bounds (the cost's R(0) for an unbounded input); where
        that problem has no stabilizing solution, the cost's own weights are added."""
        x0 = np.zeros(plant.n_states)
        A, B = plant.matrices(x0)
        Q0, N0, R0 = cost.matrices(x0, A, B)
        w = self.backup_weight / np.minimum(np.abs(lower), np.abs(upper)) ** 2
        Q = c.T @ (w[:, None] * c)
        N = c.T @ (w[:, None] * d)
        u_max = np.minimum(np.abs(u_lo), np.abs(u_hi))
        r = np.where(np.isfinite(u_max), 1.0 / u_max**2, np.diag(R0))
        R = np.diag(r) + d.T @ (w[:, None] * d)
        try:
            return np.ascontiguousarray(lqr(A, B, Q, R, N)[0])
        except RiccatiError:
            pass
        try:
            return np.ascontiguousarray(lqr(A, B, Q + Q0, R + R0, N + N0)[0])
        except RiccatiError as exc:
            raise InputError(
                f"constraints: the backup law needs an LQR gain at the origin: {exc}"
            ) from None


Rows = dict[str, list[tuple[np.ndarray, np.ndarray]]]


def _affine_rows(cost: SymbolicCost, plant: KernelPlant) -> Rows:
    """Each bounded output's entries as rows (c (n,), d (m,)) of z = c x + d u, with the
    run's parameter values; InputError for one that is not affine in (x, u)."""
    sym = cost.plant
    xs, us = list(sym.states), list(sym.inputs)
    values = dict(zip(sym.param_symbols, plant.param_values.tolist(), strict=True))
    values.update(zip(cost.param_symbols, cost.param_values.tolist(), strict=True))
    out: Rows = {}
    for name in cost.bounds:
        out[name] = []
        for e in cost.outputs_symbolic[name]:
            row = sp.Matrix([e]).jacobian(xs + us).xreplace(values)
            if row.free_symbols:
                raise InputError(
                    f"bounds[{name!r}]: the constraint layer needs outputs affine in the "
                    f"states and inputs, found {e}; the constrained optimum "
                    "(nlqr.studies.audit.constrained_optimum) takes any output"
                )
            v = np.array(row.evalf(), dtype=np.float64).ravel()
            out[name].append((v[: len(xs)], v[len(xs) :]))
    return out


def _scratch(n: int, m: int, q: int, nb: int) -> dict[str, np.ndarray]:
    z = np.zeros
    return {
        "xr": z(n), "ur": z(m), "un": z(m), "ub": z(m), "wr": z(q),
        "rk": z((RK4_WORK_ROWS, n)), "worst": z(1), "first": z(1), "zlo": z(nb), "zhi": z(nb),
    }  # fmt: skip


def no_limits(n: int, m: int, q: int) -> LimitRecords:
    """The records of a run without the layer."""
    z = np.zeros
    return LimitRecords(
        active=False, c=z((0, n)), d=z((0, m)), lower=z(0), upper=z(0), scale=z(0),
        rank=z(0, dtype=np.int64), levels=0, u_lo=np.full(m, -np.inf),
        u_hi=np.full(m, np.inf), backup=z((1, m, n)), horizon=1, substeps=1, h=1.0,
        period=1.0, extrapolate=False, iterations=1, tol=1.0, **_scratch(n, m, q, 0),
    )  # fmt: skip
