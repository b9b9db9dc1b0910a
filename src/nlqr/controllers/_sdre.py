"""The SDRE controller: the LQ problem solved afresh at every sample (seed, section 2.2)."""

from __future__ import annotations

import math
import time
from typing import Any, Literal

import numpy as np

from ..exceptions import InputError, RiccatiError
from ..model import KernelCost, QuadraticCost, SDCPlant
from ..model.abi import addresses_for, for_run
from ..riccati import solve_care
from ..riccati.kernels import dare as _dare
from ..riccati.kernels import (
    input_fault_message,
)
from ..riccati.kernels import sign as _sign
from ._base import Controller
from ._kernel import (
    DEFAULT_SOLVE,
    FrozenLQ,
    empty_history,
    extrapolate_guess,
    sdre_solve,
    sdre_solve_sampled,
)
from ._limit_kernel import limit_input
from ._limits import ConstraintLayer, LimitPlan
from ._observer import Observer

__all__ = ["DESIGNS", "SDREController"]

Fallback = Literal["last_good", "zero"]
Design = Literal["continuous", "sampled", "sampled-midpoint", "sampled-trapezoid"]
DESIGNS: tuple[Design, ...] = ("continuous", "sampled", "sampled-midpoint", "sampled-trapezoid")
"""The SDRE designs; the last two run in the compiled engine only."""


class SDREController(Controller):
    """u = -K(x) x with K(x) from the CARE at the current state, with Q(x), N(x), R(x).

    At every control sample the controller evaluates the plant's SDC matrices A(x),
    B(x) and the cost's weights at the current state, solves the infinite-horizon LQ
    problem and applies u = -K(x) x, held by the simulator until the next sample.

    Parameters
    ----------
    plant : SDCPlant
        Supplies A(x) and B(x).
    cost : QuadraticCost or KernelCost
        Supplies Q(x), N(x) and R(x) (a :class:`~nlqr.SymbolicCost` is a KernelCost).
    method : {"sign", "schur"}
        CARE method; default the seed's sign function. ``"schur"`` (scipy) runs in the
        Python engine of :func:`nlqr.simulate`.
    fallback : {"last_good", "zero"}
        What to apply where the pointwise problem has no usable solution (the seed
        says this happens only at isolated points): the last good gain (zero control
        if there is none yet), or zero control (the Python engine). Each such sample is
        counted in the ``fallback`` diagnostic.
    warm_start : bool, optional
        Start each sample from the previous samples' solutions by Newton-Kleinman
        (the last P, extrapolated quadratically from the last three; at most 3 steps,
        accepted only with the residual and Hurwitz checks; Newton-Hewer for the
        sampled designs), falling back to the sign iteration. ``diagnostics["warm"]``
        marks where it was accepted; ``iterations`` then counts Newton steps. Default:
        on with ``method="sign"`` (``benchmarks/bench_warm.py`` measured it 26-41 %
        faster per step for n = 4 to 32; the quarter car: 35 %), off with ``"schur"``.
    design : {"continuous", "sampled", "sampled-midpoint", "sampled-trapezoid"}
        ``"continuous"`` (the seed's): the CARE of the frozen model at each sample.
        ``"sampled"``: the exact sampled-data design for the zero-order hold the loop
        applies: the frozen model and weights discretized over one period (Van Loan)
        and the DARE solved by doubling (:func:`nlqr.solve_dare`), warm-started by
        Newton-Hewer steps. ``"sampled-midpoint"``: the same, solved a second time with
        the model frozen at the state predicted half a hold ahead (one RK4 step of the
        plant with the first solve's control), and that gain applied: about twice the
        step time, for plants whose A(x) changes within a hold (the quarter car's
        cubic damper on the 11 cm bump). ``"sampled-trapezoid"``: the sampled-data
        design of the model averaged over the hold's two ends, (A(x) + A(x+)) / 2 and
        likewise B, Q, N and R, where x+ is the state predicted one hold ahead with the
        last good gain: one solve a sample (docs/theory.md: 1.004-1.023x the optimum on
        the quarter car's regulation problems, against 1.004-1.079x for the midpoint).
        The last two run in the compiled engine.
    control_rate : float, optional
        The rate the controller is sampled at, Hz; default the rate
        :func:`nlqr.simulate` samples it at (which checks that a given one matches).
    preview : float or None
        Road preview, s (default None: the controller does not know the road;
        compiled engine). The SDRE gain is joined by the LQ feed-forward of the
        disturbance over the next ``preview`` seconds, held at its last previewed value
        beyond them (0: the current disturbance, held), computed at each sample from the
        frozen A(x), B(x), E(x) and P(x): continuous-time for ``design="continuous"``,
        the exact discrete-time one for the hold with the sampled designs
        (:mod:`nlqr.controllers._kernel`). The disturbance is read ahead from the run's
        own (a camera that sees the true road). The feed-forward is optimal for a cost
        that does not depend on the disturbance directly.
    preview_noise : float
        Standard deviation of white Gaussian noise added to each previewed disturbance
        sample, in the disturbance's unit (m for a road).
    preview_seed : int
        Seed of that noise.
    observer : Observer, optional
        Output feedback (compiled engine): the controller uses the estimate of this
        filter, which runs in the same compiled loop (:class:`~nlqr.Observer`); the
        estimate is in ``diagnostics["xhat"]`` (steps + 1, n), the samples whose dual
        CARE kept the last gain in ``diagnostics["observer_fallback"]`` and, timed, the
        observer step's wall time in ``diagnostics["observer_time"]`` (s);
        ``solve_time`` is then the control step alone. Default: full-state feedback.
    constraints : ConstraintLayer, optional
        Keep the cost's hard bounds (:attr:`nlqr.SymbolicCost.bounds`) by the
        constraint layer (:class:`~nlqr.ConstraintLayer`), in both engines: the SDRE
        input is changed, by as little as it can, where a rollout of the model shows it
        would cross a bound. The result reports the layer's work
        (``diagnostics["constraint_blend"]``, :attr:`~nlqr.SimulationResult.infeasible_samples`)
        and the largest violation of each bound over every RK4 stage
        (:attr:`~nlqr.SimulationResult.bound_violations`).

    Raises
    ------
    nlqr.InputError
        For an unknown method or fallback, a cost built for another plant, and (when
        called) non-finite matrices or a negative weight at the state.

    Notes
    -----
    With constant A, B, Q, R and N this is exactly fixed-gain LQR: the same solver
    returns the same gain at every sample.
    """

    __slots__ = (
        "plant", "cost", "method", "fallback", "warm_start", "design", "control_rate",
        "preview", "preview_noise", "preview_seed", "observer", "constraints",
        "_last_k", "_log", "_warm", "_dws", "_limits",
        "_limit_log",
    )  # fmt: skip

    def __init__(
        self,
        plant: SDCPlant,
        cost: QuadraticCost | KernelCost,
        *,
        method: Literal["sign", "schur"] = "sign",
        fallback: Fallback = "last_good",
        warm_start: bool | None = None,
        design: Design = "continuous",
        control_rate: float | None = None,
        preview: float | None = None,
        preview_noise: float = 0.0,
        preview_seed: int = 0,
        observer: Observer | None = None,
        constraints: ConstraintLayer | None = None,
    ) -> None:
        if design not in DESIGNS:
            raise InputError(f"design: expected one of {', '.join(DESIGNS)}, found {design!r}")
        if control_rate is not None and not (
            isinstance(control_rate, int | float) and 0 < control_rate < math.inf
        ):
            raise InputError(f"control_rate: expected a rate > 0 Hz, found {control_rate!r}")
        if preview is not None and not (
            isinstance(preview, int | float)
            and not isinstance(preview, bool)
            and math.isfinite(preview)
            and preview >= 0
        ):
            raise InputError(f"preview: expected None or a finite time >= 0 s, found {preview!r}")
        if not (isinstance(preview_noise, int | float) and math.isfinite(preview_noise)
                and preview_noise >= 0):  # fmt: skip
            raise InputError(
                f"preview_noise: expected a finite number >= 0, found {preview_noise!r}"
            )
        if observer is not None and not isinstance(observer, Observer):
            raise InputError(f"observer: expected an Observer, found {type(observer).__name__}")
        if constraints is not None and not isinstance(constraints, ConstraintLayer):
            raise InputError(
                f"constraints: expected a ConstraintLayer, found {type(constraints).__name__}"
            )
        if method not in ("sign", "schur"):
            raise InputError(f"method: expected 'sign' or 'schur', found {method!r}")
        if fallback not in ("last_good", "zero"):
            raise InputError(f"fallback: expected 'last_good' or 'zero', found {fallback!r}")
        if not isinstance(cost, QuadraticCost | KernelCost):
            raise InputError(
                f"cost: expected a QuadraticCost, SymbolicCost or KernelCost, found "
                f"{type(cost).__name__}"
            )
        if isinstance(cost, KernelCost):
            cost.check_plant(plant)
        if warm_start is None:
            warm_start = method == "sign"
        if warm_start and method != "sign":
            raise InputError("warm_start: needs method='sign' (the compiled Newton-Kleinman step)")
        self.plant = plant
        self.cost = cost
        self.method = method
        self.fallback = fallback
        self.warm_start = bool(warm_start)
        self.design = design
        self.control_rate = None if control_rate is None else float(control_rate)
        self.preview = None if preview is None else float(preview)
        self.preview_noise = float(preview_noise)
        self.preview_seed = int(preview_seed)
        self.observer = observer
        self.constraints = constraints
        self.reset()

    def reset(self) -> None:
        self._limits: tuple[Any, LimitPlan] | None = None
        self._limit_log: list[tuple[float, bool]] = []
        self._last_k: np.ndarray | None = None
        self._log: list[tuple[float, int, float, float, bool, bool]] = []
        n, m = self.plant.n_states, self.plant.n_inputs
        kernel_path = self.warm_start or self.design != "continuous"
        # (good samples in a row, P and its two predecessors, the kernels' workspace)
        self._warm = (0, *empty_history(n), _sign.make_workspace(n, m)) if kernel_path else None
        self._dws = _dare.make_dare_workspace(n, m) if self.design != "continuous" else None

    def gain(self, x: np.ndarray) -> tuple[np.ndarray, int, float, bool]:
        """``(K (m, n), iterations, residual, fallback_used)`` at state ``x``."""
        K, it, res, fell_back, _ = self._gain(x)
        return K, it, res, fell_back

    def _gain(self, x: np.ndarray) -> tuple[np.ndarray, int, float, bool, bool]:
        """:meth:`gain` and whether the warm start was accepted."""
        A = self.plant.A(x)
        B = self.plant.B(x)
        Q, N, R = self.cost.matrices(x, A, B)
        if self.design not in ("continuous", "sampled"):
            raise InputError(
                f"design: {self.design!r} runs in the compiled loop only (nlqr.simulate)"
            )
        if self._warm is not None:
            return self._kernel_gain(A, B, Q, N, R)
        try:
            sol = solve_care(A, B, Q, R, N, method=self.method)
        except RiccatiError:
            return (*self._fall_back(B.shape[1], A.shape[0]), False)
        self._last_k = sol.K
        return sol.K, sol.iterations, sol.residual, False, False

    def _kernel_gain(
        self, A: np.ndarray, B: np.ndarray, Q: np.ndarray, N: np.ndarray, R: np.ndarray
    ) -> tuple[np.ndarray, int, float, bool, bool]:
        """The compiled loop's step: warm start and/or the sampled-data design."""
        assert self._warm is not None
        streak, p, p_old, p_older, ws = self._warm
        n, m = B.shape
        warm = self.warm_start and streak >= 1
        if warm:
            extrapolate_guess(p, p_old, p_older, streak)
        k, acl = np.zeros((m, n)), np.zeros((n, n))
        a, b, q, nm, r = (np.ascontiguousarray(v, dtype=np.float64) for v in (A, B, Q, N, R))
        lq = FrozenLQ(a, b, q, nm, r)
        if self._dws is not None:
            if self.control_rate is None:
                raise InputError(
                    f"control_rate: design={self.design!r} needs the sample rate (Hz); "
                    "pass it here or run the controller with nlqr.simulate"
                )
            status, detail, it, res, used = sdre_solve_sampled(
                lq, 1.0 / self.control_rate, DEFAULT_SOLVE, warm, self._dws, p, k
            )
        else:
            status, detail, it, res, used = sdre_solve(lq, DEFAULT_SOLVE, warm, ws, acl, p, k)
        if status == _sign.INVALID_INPUT:
            raise InputError(input_fault_message(detail, {"A": a, "B": b, "Q": q, "R": r, "N": nm}))
        if status != _sign.OK:
            self._warm = (0, p, p_old, p_older, ws)
            return (*self._fall_back(m, n), bool(used))
        self._warm = (streak + 1, p, p_old, p_older, ws)
        self._last_k = k
        return k, it, res, False, bool(used)

    def _fall_back(self, m: int, n: int) -> tuple[np.ndarray, int, float, bool]:
        if self.fallback == "last_good" and self._last_k is not None:
            return self._last_k, 0, np.nan, True
        return np.zeros((m, n)), 0, np.nan, True

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        K, iters, residual, fell_back, warm = self._gain(x)
        u = -(K @ x)
        self._log.append((t, iters, residual, time.perf_counter() - start, fell_back, warm))
        return u

    def limit(
        self, x: np.ndarray, u: np.ndarray, w: np.ndarray, w_last: np.ndarray | None = None
    ) -> None:
        """The constraint layer on the input ``u`` (m,) at state ``x`` (n,), in place:
        what :func:`nlqr.simulate` applies after each call of the controller when it
        has ``constraints``. ``w`` (q,) is the disturbance now and ``w_last`` the one a
        sample ago (None at the first sample): the rollout extrapolates their rate of
        change. Its theta and whether the sample was infeasible are logged with the
        sample."""
        kern, plan = self._limit_plan()
        lim = plan.records
        rows = [w] if w_last is None else [w_last, w]
        theta, level = limit_input(
            kern, plan.params, lim, np.ascontiguousarray(x, dtype=np.float64), u,
            np.ascontiguousarray(rows, dtype=np.float64), len(rows) - 1, -1,
        )  # fmt: skip
        self._limit_log.append((theta, level < lim.levels))

    def _limit_plan(self) -> tuple[Any, LimitPlan]:
        """The constraint layer's kernel addresses and plan (made at the first call)."""
        if self._limits is None:
            assert self.constraints is not None
            kp = self.plant.kernel_plant()
            if kp is None or not isinstance(self.cost, KernelCost):
                raise InputError(
                    "constraints: needs a plant with kernels and a SymbolicCost with bounds"
                )
            if self.control_rate is None:
                raise InputError(
                    "control_rate: the constraint layer needs the sample rate (Hz); pass it "
                    "here or run the controller with nlqr.simulate"
                )
            plan = self.constraints.plan(kp, self.cost, 1.0 / self.control_rate)
            self._limits = (for_run(addresses_for(kp, self.cost)), plan)
        return self._limits

    def limit_plan(self) -> tuple[Any, LimitPlan] | None:
        """The constraint layer's kernel addresses and plan, where it has run (for the
        run's report of its bounds)."""
        return self._limits

    def diagnostics(self) -> dict[str, np.ndarray]:
        """Per sample: ``t`` (s), ``iterations``, ``residual``, ``solve_time`` (s, matrices
        + solve + gain), ``fallback`` (bool) and ``warm`` (the warm start was accepted)."""
        if not self._log:
            cols: list[tuple] = [(), (), (), (), (), ()]
        else:
            cols = list(zip(*self._log, strict=True))
        out = {
            "t": np.asarray(cols[0], dtype=float),
            "iterations": np.asarray(cols[1], dtype=np.int64),
            "residual": np.asarray(cols[2], dtype=float),
            "solve_time": np.asarray(cols[3], dtype=float),
            "fallback": np.asarray(cols[4], dtype=bool),
            "warm": np.asarray(cols[5], dtype=bool),
        }
        if self.constraints is not None:
            lim = list(zip(*self._limit_log, strict=True)) or [(), ()]
            out["constraint_blend"] = np.asarray(lim[0], dtype=float)
            out["constraint_infeasible"] = np.asarray(lim[1], dtype=bool)
        return out
