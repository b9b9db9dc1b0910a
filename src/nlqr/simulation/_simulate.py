"""Fixed-step closed-loop simulation with a zero-order hold between control samples.

One function, :func:`simulate`, runs every closed loop. It has two engines with one
integrator (:mod:`nlqr.integrate`), one zero-order hold and one cost integration: the
compiled loop (:mod:`nlqr.simulation._loop`), for nlqr's own controllers on a plant with
kernels, and Python, which calls any :class:`~nlqr.Controller` at every sample.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
import scipy.linalg

from ..controllers import Controller, LQRController, PassiveController, SDREController
from ..controllers.kernels import DEFAULT_SOLVE, FrozenLQ, sdre_solve, sdre_solve_sampled
from ..controllers.limits import no_limits
from ..exceptions import InputError, NLQRWarning, RiccatiError, SimulationError
from ..integrate import RK4_WORK_ROWS, rk4_stepper
from ..model import KernelCost, KernelPlant, QuadraticCost, SDCPlant
from ..model.abi import fault_message
from ..riccati import discretize_lq, solve_care, solve_dare
from ..riccati.kernels import (
    dare,
    input_fault_message,
    sign,
)
from ..roads import Road
from . import _loop
from ._observer import observer_records
from ._result import SimulationResult

__all__ = ["ENGINES", "simulate"]

OnFallback = Literal["warn", "raise", "ignore"]
Engine = Literal["auto", "compiled", "python"]
ENGINES: tuple[Engine, ...] = ("auto", "compiled", "python")
"""The engines of :func:`simulate`."""
Disturbance = Road | Callable[[np.ndarray], Any] | None
Cost = QuadraticCost | KernelCost

_DESIGN_CODES = {
    "continuous": _loop.Design.CONTINUOUS,
    "sampled": _loop.Design.SAMPLED,
    "sampled-midpoint": _loop.Design.SAMPLED_MIDPOINT,
    "sampled-trapezoid": _loop.Design.SAMPLED_TRAPEZOID,
}
_DIVERGED_GROWTH = 100.0
"""A model fault at a state more than this many times larger than any the run started
from (|x| > 100 (1 + |x0|)) is reported as the closed loop's divergence, not as the
model's fault: an A(x) that overflows at |x| = 4.6e5 m says the loop ran away."""


def simulate(
    plant: SDCPlant,
    controller: Controller,
    disturbance: Disturbance = None,
    *,
    t_final: float,
    control_rate: float = 1000.0,
    substeps: int = 10,
    x0: Any = None,
    cost: Cost | None = None,
    engine: Engine = "auto",
    timed: bool = False,
    on_fallback: OnFallback = "warn",
) -> SimulationResult:
    """Simulate ``plant`` under ``controller`` with the disturbance ``disturbance``.

    The controller is sampled at ``control_rate`` and its output held (zero-order
    hold); between samples the plant's true dynamics ``f(t, x, u, w)`` are integrated
    by the classical fourth-order Runge-Kutta method with ``substeps`` equal steps per
    sample, so the step is ``dt = 1 / (control_rate * substeps)``. The running cost,
    where there is one, is integrated with the same steps, so J is the integral of
    L(x(t), u) with the input held, not a quadrature over the samples.

    Parameters
    ----------
    plant : SDCPlant
        The plant: a :class:`~nlqr.SymbolicPlant`, :class:`~nlqr.KernelPlant`,
        :class:`~nlqr.FunctionPlant` or a built-in such as :class:`~nlqr.QuarterCar`.
    controller : Controller
        :class:`~nlqr.SDREController` (its options: the design, road preview, output
        feedback by an :class:`~nlqr.Observer`, warm start), :class:`~nlqr.LQRController`,
        :class:`~nlqr.PassiveController`, or a controller of your own (a
        :class:`~nlqr.Controller` subclass). Reset before the run.
    disturbance : Road or callable, optional
        w(t): a :class:`~nlqr.Road` (its height, for a plant with one disturbance; a
        plant with a ``road_input`` method, such as the realistic
        :class:`~nlqr.QuarterCar`, reads the road through it) or a vectorised callable
        from times (k,) to (k, q) (or (k,) for q = 1); default zero.
    t_final : float
        Duration, s (> 0).
    control_rate : float
        Control samples per second, Hz (default 1 kHz).
    substeps : int
        Integrator steps per control sample (default 10: dt = 0.1 ms at 1 kHz, which
        resolves the quarter car's ~10 Hz wheel hop with 1000 steps per period; see
        ``tests/simulation/test_convergence.py`` for the step-halving check).
    x0 : array_like, shape (n,), optional
        Initial state; default zero.
    cost : QuadraticCost or KernelCost, optional
        Cost whose running integral is recorded in :attr:`SimulationResult.cost`;
        default the controller's own (``controller.cost``), if it has one. A passive or
        LQR run is scored with it.
    engine : {"auto", "compiled", "python"}
        ``"compiled"``: the whole loop compiled by numba (:mod:`nlqr.simulation._loop`),
        for an SDREController (``method="sign"``, ``fallback="last_good"``), an
        LQRController or a PassiveController with a KernelCost (a
        :class:`~nlqr.SymbolicCost` is one) on a plant with kernels. ``"python"``: the
        controller is called from Python at every sample (any controller; an
        SDREController then solves with the same compiled kernels, or scipy's Schur
        method). ``"auto"`` (default): compiled where it applies. The engines agree to
        about 1e-9 cold and 1e-6 with the warm start (``tests/simulation/test_compiled.py``).
    timed : bool
        Compiled engine: record each control step's wall time (matrices + solve + gain)
        in ``diagnostics["solve_time"]`` (s), otherwise NaN; the clock (libc's
        ``clock_gettime``) adds about 25 ns a step. The Python engine always records it.
    on_fallback : {"warn", "raise", "ignore"}
        What to do when any control sample fell back (no usable CARE solution there):
        an :class:`~nlqr.NLQRWarning` (default), a :class:`~nlqr.SimulationError`, or
        nothing. The count is always in :attr:`SimulationResult.fallbacks`.

    Returns
    -------
    SimulationResult
        With an SDREController, ``diagnostics`` holds per sample ``t``, ``iterations``,
        ``residual``, ``solve_time``, ``fallback`` and ``warm``; with an observer also
        ``xhat``, ``observer_fallback`` and ``observer_time`` (see
        :class:`SimulationResult`).

    Raises
    ------
    nlqr.InputError
        For a non-positive duration, rate or step count, a wrongly shaped ``x0`` or
        disturbance, a cost built for another plant, an engine that cannot run the
        controller's options, or a kernel or weight fault (with the time and state).
    nlqr.SimulationError
        When the run diverged (the state or control no longer finite, or the model no
        longer finite far from where the run began), or with ``on_fallback="raise"``.

    Examples
    --------
    >>> import nlqr
    >>> car = nlqr.QuarterCar()
    >>> cost = nlqr.sdw_cost(car)
    >>> res = nlqr.simulate(car, nlqr.SDREController(car, cost), nlqr.Bump(a=0.01),
    ...                     t_final=0.2)  # doctest: +SKIP
    """
    _check_on_fallback(on_fallback)
    if engine not in ENGINES:
        raise InputError(f"engine: expected one of {', '.join(ENGINES)}, found {engine!r}")
    if not isinstance(controller, Controller):
        raise InputError(
            "controller: expected a Controller (SDREController, LQRController, "
            f"PassiveController or a subclass of nlqr.Controller), found "
            f"{type(controller).__name__}"
        )
    rate = getattr(controller, "control_rate", None)
    if rate is not None and rate != control_rate:
        raise InputError(
            f"control_rate: the controller was designed for {rate} Hz, the simulation "
            f"samples it at {control_rate} Hz"
        )
    disturbance = _as_disturbance(plant, disturbance)
    cost = getattr(controller, "cost", None) if cost is None else cost
    why_not = _why_not_compiled(plant, controller, cost)
    if engine == "compiled" and why_not:
        raise InputError(f"engine='compiled': {why_not}")
    if engine == "python" or why_not:
        _check_python_options(controller, why_not or "engine='python' was asked for")
        return _simulate_python(
            plant, controller, disturbance, cost, t_final=t_final, control_rate=control_rate,
            substeps=substeps, x0=x0, on_fallback=on_fallback,
        )  # fmt: skip
    assert isinstance(cost, KernelCost)
    return _simulate_compiled(
        plant, controller, disturbance, cost, t_final=t_final, control_rate=control_rate,
        substeps=substeps, x0=x0, timed=timed, on_fallback=on_fallback,
    )  # fmt: skip


def _why_not_compiled(plant: SDCPlant, controller: Controller, cost: Cost | None) -> str:
    """Why the compiled engine cannot run this loop ("" where it can)."""
    if type(controller) not in (SDREController, LQRController, PassiveController):
        # a subclass may change what the controller does: only Python calls it
        return f"the controller is a {type(controller).__name__}, called from Python"
    if plant.kernel_plant() is None:
        return (
            f"the plant, a {type(plant).__name__}, has no compiled kernels (write it as a "
            "SymbolicPlant or KernelPlant)"
        )
    if not isinstance(cost, KernelCost):
        found = "none" if cost is None else f"a {type(cost).__name__}"
        return f"it needs a SymbolicCost or KernelCost to score the run, found {found}"
    if isinstance(controller, SDREController):
        if controller.method != "sign":
            return f"SDREController(method={controller.method!r}) runs in Python"
        if controller.fallback != "last_good":
            return f"SDREController(fallback={controller.fallback!r}) runs in Python"
        if controller.cost is not cost:
            return "the run is scored with another cost than the controller's"
    return ""


def _check_python_options(controller: Controller, why_not: str) -> None:
    """Refuse the SDREController options only the compiled engine has."""
    if not isinstance(controller, SDREController):
        return
    options = {
        "design": controller.design not in ("continuous", "sampled"),
        "preview": controller.preview is not None,
        "observer": controller.observer is not None,
    }
    for name, compiled_only in options.items():
        if compiled_only:
            value = getattr(controller, name)
            shown = type(value).__name__ if name == "observer" else repr(value)
            raise InputError(
                f"SDREController({name}={shown}) runs only in the compiled engine, which "
                f"cannot run this loop: {why_not}"
            )


def _simulate_python(
    plant: SDCPlant,
    controller: Controller,
    disturbance: Disturbance,
    cost: Cost | None,
    *,
    t_final: float,
    control_rate: float,
    substeps: int,
    x0: Any,
    on_fallback: str,
) -> SimulationResult:
    """The Python engine: the controller called at every sample."""
    n, m = plant.n_states, plant.n_inputs
    x, samples, steps, h, w_half = _grid(plant, disturbance, t_final, control_rate, substeps, x0)
    integrand = None if cost is None else _integrand(plant, cost)
    if isinstance(controller, SDREController) and controller.control_rate is None:
        controller.control_rate = float(control_rate)
    controller.reset()
    xs = np.full((steps + 1, n), np.nan)
    us = np.zeros((steps + 1, m))
    js = np.full(steps + 1, np.nan)
    xs[0] = x
    with np.errstate(over="ignore", invalid="ignore"):  # divergence is reported below
        _integrate(
            plant, controller, integrand, x, out=(xs, us, js), w_half=w_half, substeps=substeps,
            h=h,
        )  # fmt: skip
    _raise_if_diverged(xs, h)
    if cost is not None:
        _raise_if_cost_not_finite(js, xs, h)
    diagnostics = controller.diagnostics()
    _report_fallbacks(diagnostics.get("fallback"), on_fallback)
    w = w_half[::2]
    tail = float("nan")
    if cost is not None:
        sampled = getattr(controller, "design", "continuous") == "sampled"
        tail = _tail_cost(
            plant, cost, xs[-1], active=controller.is_feedback,
            period=1.0 / control_rate if sampled else None,
        )  # fmt: skip
    limited = controller.limit_plan() if isinstance(controller, SDREController) else None
    extremes: dict[str, tuple[float, float]] = {}
    if limited is not None:
        kern, plan = limited
        extremes = plan.extremes(kern, xs, us, w_half, h)
    return SimulationResult(
        t=np.arange(steps + 1) * h,
        x=xs,
        u=us,
        w=w,
        outputs=plant.outputs(xs, us, w),
        cost=js,
        cost_tail=tail,
        diagnostics=diagnostics,
        dt=h,
        control_rate=float(control_rate),
        bounds={} if limited is None else limited[1].bounds,
        bound_extremes=extremes,
    )


def _integrate(
    plant: SDCPlant,
    controller: Controller,
    integrand: Callable[[np.ndarray, np.ndarray], float] | None,
    x: np.ndarray,
    *,
    out: tuple[np.ndarray, np.ndarray, np.ndarray],
    w_half: np.ndarray,
    substeps: int,
    h: float,
) -> None:
    """RK4 with a zero-order hold of the controller's output; fills ``out`` = (states,
    inputs, cost integral) at every step."""
    xs, us, js = out
    samples = (us.shape[0] - 1) // substeps
    f = plant.rhs
    m = us.shape[1]
    u = np.zeros(m)

    def stage(j: int, stage: int, t: float, x: np.ndarray, out: np.ndarray) -> float:
        out[:] = f(t, x, u, w_half[2 * j + (stage + 1) // 2])
        return 0.0 if integrand is None else integrand(x, u)

    step = rk4_stepper(stage)
    layered = (
        controller
        if isinstance(controller, SDREController) and controller.constraints is not None
        else None
    )
    work = np.zeros((RK4_WORK_ROWS, x.size))
    x0, x = x, x.copy()
    J = 0.0
    js[0] = 0.0
    for s in range(samples):
        k0 = s * substeps
        if not np.all(np.isfinite(x)):
            return  # diverged; reported by _raise_if_diverged
        try:
            u[:] = np.asarray(controller(k0 * h, x.copy()), dtype=np.float64).reshape(m)
            if layered is not None:  # the constraint layer, with the disturbance now
                w_last = w_half[2 * (k0 - substeps)] if s > 0 else None
                layered.limit(x, u, w_half[2 * k0], w_last)
        except InputError:  # the model is not finite where the loop ran away to
            _raise_if_ran_away(x, x0, k0 * h)
            raise
        if not np.all(np.isfinite(u)):
            _raise_if_ran_away(x, x0, k0 * h)
            raise SimulationError(
                f"the controller returned a non-finite control at t = {k0 * h:.4f} s, "
                f"x = {x.tolist()}"
            )
        for j in range(k0, k0 + substeps):
            J += step(j, j * h, h, x, work)
            if integrand is not None:
                js[j + 1] = J
            xs[j + 1] = x
            us[j] = u
    us[-1] = u


def _integrand(plant: SDCPlant, cost: Cost) -> Callable[[np.ndarray, np.ndarray], float]:
    """The running cost L(x, u) of ``cost`` on ``plant``."""
    if isinstance(cost, KernelCost):
        cost.check_plant(plant)
        return cost.running
    if isinstance(cost, QuadraticCost):
        return lambda x, u: cost.running(x, u, plant.A(x), plant.B(x))
    raise InputError(f"cost: expected a QuadraticCost or KernelCost, found {type(cost).__name__}")


def _tail_cost(
    plant: SDCPlant, cost: Cost, x: np.ndarray, *, active: bool, period: float | None = None
) -> float:
    """x'Px at the final state from the frozen final matrices (see SimulationResult).

    P is the CARE solution for a continuous design, the DARE solution of the exactly
    discretized problem for a sampled one (``period``: its hold, s), and the Lyapunov
    solution of the open loop for a passive run.
    """
    if not np.all(np.isfinite(x)):
        return float("nan")
    A, B = plant.A(x), plant.B(x)
    Q, N, R = cost.matrices(x, A, B)
    if active:
        P = _frozen_riccati(A, B, Q, N, R, period)
        if P is None:
            try:
                if period is None:
                    P = solve_care(A, B, Q, R, N).P
                else:
                    Phi, Gam, Qd, Nd, Rd = discretize_lq(A, B, Q, R, N, period=period)
                    P = solve_dare(Phi, Gam, Qd, Rd, Nd).P
            except RiccatiError:
                return float("nan")
    else:
        if not np.all(np.linalg.eigvals(A).real < 0):
            return float("inf") if float(x @ Q @ x) > 0 else 0.0
        P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    return float(x @ P @ x)


def _frozen_riccati(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    N: np.ndarray | None,
    R: np.ndarray,
    period: float | None,
) -> np.ndarray | None:
    """P of the frozen problem by the SDRE step's own compiled solve (the controller's
    cold solve: sign method, residual check and Hurwitz certificate; for a sampled
    design, Van Loan and the DARE by doubling), or None where it has no answer (the
    caller then asks :func:`~nlqr.solve_care` / :func:`~nlqr.solve_dare`, with their
    balanced fallbacks). Its callees are compiled for every run already, so a fresh
    machine's first run compiles only the step itself here (about 4 s), where the
    public solvers compiled their forward-error bound (about 25 s) for a P that the
    bound does not change."""
    n, m = B.shape
    a, b, q, r = (np.ascontiguousarray(v, dtype=float) for v in (A, B, Q, R))
    nm = np.zeros((n, m)) if N is None else np.ascontiguousarray(N, dtype=float)
    p, k = np.zeros((n, n)), np.zeros((m, n))
    lq = FrozenLQ(a, b, q, nm, r)
    if period is None:
        ws, acl = sign.make_workspace(n, m), np.empty((n, n))
        status = sdre_solve(lq, DEFAULT_SOLVE, False, ws, acl, p, k)[0]
    else:
        dws = dare.make_dare_workspace(n, m)
        status = sdre_solve_sampled(lq, float(period), DEFAULT_SOLVE, False, dws, p, k)[0]
    return p if status == sign.OK else None


def _check_on_fallback(on_fallback: str) -> None:
    if on_fallback not in ("warn", "raise", "ignore"):
        raise InputError(
            f"on_fallback: expected 'warn', 'raise' or 'ignore', found {on_fallback!r}"
        )


def _report_fallbacks(fallback: np.ndarray | None, on_fallback: str) -> None:
    if fallback is None or on_fallback == "ignore":
        return
    count = int(np.count_nonzero(fallback))
    if count == 0:
        return
    first = int(np.flatnonzero(fallback)[0])
    msg = (
        f"{count} of {fallback.size} control samples fell back to the last good gain (the "
        f"first at sample {first}): the pointwise LQ problem had no stabilizing solution "
        "there; check that (A(x), B(x)) is stabilizable along the trajectory "
        "(nlqr.check_stabilizability(plant, states)) and that the weights are right"
    )
    if on_fallback == "raise":
        raise SimulationError(msg)
    warnings.warn(msg, NLQRWarning, stacklevel=3)


def _raise_if_diverged(xs: np.ndarray, h: float) -> None:
    if np.isfinite(xs.sum()):  # one pass; a NaN or Inf anywhere makes the sum non-finite
        return
    bad = np.flatnonzero(~np.isfinite(xs).all(axis=1))
    if bad.size:
        raise SimulationError(_diverged_message(bad[0] * h, "the state is no longer finite"))


def _raise_if_cost_not_finite(js: np.ndarray, xs: np.ndarray, h: float) -> None:
    """Refuse a running cost integral that became non-finite while the states stayed
    finite (the running cost itself returned NaN or Inf there)."""
    if np.isfinite(js[-1]):  # the integral is a running sum: one bad step spoils the rest
        return
    k = int(np.flatnonzero(~np.isfinite(js))[0])
    raise InputError(
        f"cost: the running cost is not finite between t = {(k - 1) * h:.6g} and "
        f"{k * h:.6g} s, from x = {xs[k - 1].tolist()}: check the running cost (kernel "
        "running) there"
    )


def _grid(
    plant: SDCPlant | KernelPlant,
    disturbance: Disturbance,
    t_final: float,
    control_rate: float,
    substeps: int,
    x0: Any,
) -> tuple[np.ndarray, int, int, float, np.ndarray]:
    """Validate the run settings; ``(x0, samples, steps, h, w at every h/2 (2 steps + 1, q))``."""
    if not (isinstance(t_final, int | float) and t_final > 0 and math.isfinite(t_final)):
        raise InputError(f"t_final: expected a finite duration > 0 s, found {t_final!r}")
    if not (
        isinstance(control_rate, int | float) and control_rate > 0 and math.isfinite(control_rate)
    ):
        raise InputError(f"control_rate: expected a finite rate > 0 Hz, found {control_rate!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise InputError(f"substeps: expected a positive integer, found {substeps!r}")
    n, q = plant.n_states, plant.n_disturbances
    try:
        x = np.zeros(n) if x0 is None else np.array(x0, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"x0: expected a real vector of length {n}, found {x0!r}") from exc
    if x.shape != (n,):
        raise InputError(f"x0: expected shape ({n},), found {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"x0: expected finite entries, found {x.tolist()}")
    samples = int(round(t_final * control_rate))
    if samples < 1:
        raise InputError(
            f"t_final: {t_final} s at {control_rate} Hz is less than one control sample"
        )
    steps = samples * substeps
    h = 1.0 / (control_rate * substeps)
    half_t = np.arange(2 * steps + 1) * (0.5 * h)  # every Runge-Kutta stage time
    return x, samples, steps, h, _disturbance(disturbance, half_t, q)


def _preview(
    disturbance: Disturbance,
    q: int,
    samples: int,
    period: float,
    preview: float | None,
    noise: float,
    seed: int,
) -> tuple[int, np.ndarray]:
    """``(preview steps, the previewed w at the sample times (samples + steps + 1, q))``."""
    if not (isinstance(noise, int | float) and math.isfinite(noise) and noise >= 0):
        raise InputError(f"preview_noise: expected a finite number >= 0, found {noise!r}")
    if preview is None:
        return 0, np.zeros((1, q))
    if not (
        isinstance(preview, int | float)
        and not isinstance(preview, bool)
        and math.isfinite(preview)
        and preview >= 0
    ):
        raise InputError(f"preview: expected None or a finite time >= 0 s, found {preview!r}")
    if q == 0 or disturbance is None:
        raise InputError("preview: the plant has no disturbance input to preview")
    steps = int(round(preview / period))
    t = np.arange(samples + steps + 1) * period
    w = _disturbance(disturbance, t, q)
    if noise > 0:
        w = w + noise * np.random.default_rng(seed).standard_normal(w.shape)
    return steps, np.ascontiguousarray(w)


def _disturbance(disturbance: Disturbance, t: np.ndarray, q: int) -> np.ndarray:
    """w(t) at the times ``t`` (k,), as a C-contiguous (k, q) array."""
    if disturbance is None:
        return np.zeros((t.size, q))
    if isinstance(disturbance, Road):
        if q != 1:
            raise InputError(
                f"disturbance: a Road gives one signal, but the plant has {q} disturbances"
            )
        values = disturbance.height(t)
    elif callable(disturbance):
        values = disturbance(t)
    else:
        raise InputError(
            "disturbance: expected a Road or a callable t -> w(t), found "
            f"{type(disturbance).__name__}"
        )
    w = np.asarray(values, dtype=np.float64)
    if w.shape == (t.size,) and q == 1:
        w = w.reshape(-1, 1)
    if w.shape != (t.size, q):
        raise InputError(
            f"disturbance: expected w(t) of shape ({t.size}, {q}) for {t.size} times, "
            f"found {w.shape}"
        )
    if not np.all(np.isfinite(w)):
        raise InputError("disturbance: expected finite values")
    return np.ascontiguousarray(w)


def _simulate_compiled(
    plant: SDCPlant,
    controller: Controller,
    disturbance: Disturbance,
    cost: KernelCost,
    *,
    t_final: float,
    control_rate: float,
    substeps: int,
    x0: Any,
    timed: bool,
    on_fallback: str,
) -> SimulationResult:
    """The compiled engine (:func:`nlqr.simulation._loop.closed_loop`)."""
    kp = plant.kernel_plant()
    assert kp is not None
    cost.check_plant(kp)
    x, samples, steps, h, w_half = _grid(kp, disturbance, t_final, control_rate, substeps, x0)
    kp.validate(x)
    cost.validate(x)
    n, m, q = kp.n_states, kp.n_inputs, kp.n_disturbances
    period = substeps * h
    sdre = controller if isinstance(controller, SDREController) else None
    design = "continuous" if sdre is None else sdre.design
    observer = None if sdre is None else sdre.observer
    preview_steps, w_preview = (0, np.zeros((1, q))) if sdre is None else _preview(
        disturbance, q, samples, period, sdre.preview, sdre.preview_noise, sdre.preview_seed
    )  # fmt: skip
    if sdre is not None and sdre.constraints is not None and sdre.preview is None:
        # the layer's rollout reads the current disturbance: w at the sample times, the
        # rows of w_half the Python engine reads too
        w_preview = np.ascontiguousarray(w_half[:: 2 * substeps])
    gain = np.zeros((m, n))
    mode = _loop.ControlMode.SDRE
    if isinstance(controller, PassiveController):
        mode = _loop.ControlMode.PASSIVE
    elif isinstance(controller, LQRController):
        mode = _loop.ControlMode.FIXED_GAIN
        if controller.K.shape != (m, n):
            raise InputError(f"K: expected shape ({m}, {n}), found {controller.K.shape}")
        gain = np.ascontiguousarray(controller.K)
    buf = _loop.make_buffers(n, m, q)
    out = _loop.make_output(n, m, samples, substeps, observed=observer is not None)
    if observer is None:
        obs, obuf = _loop.no_observer(n, m)
    else:
        obs, obuf = observer_records(observer, kp, samples, 1.0 / period, substeps)
    problem = _loop.LoopProblem(
        pp=kp.param_values,
        cp=cost.param_values,
        x0=x,
        w_half=w_half,
        w_preview=w_preview,
        gain=gain,
    )
    settings = _loop.LoopSettings(
        h=h,
        substeps=substeps,
        control=int(mode),
        design=int(_DESIGN_CODES[design]),
        warm=sdre is not None and sdre.warm_start,
        timed=bool(timed),
        preview=sdre is not None and sdre.preview is not None,
        preview_steps=preview_steps,
        solve=DEFAULT_SOLVE,
    )
    layer = None if sdre is None else sdre.constraints
    plan = None if layer is None else layer.plan(kp, cost, period)
    lim = no_limits(n, m, q) if plan is None else plan.records
    loop = _loop.loop_for(kp, cost)
    stop, sample, detail = loop(problem, settings, buf, out, obs, obuf, lim)
    t_stop = sample * period
    if stop == _loop.LoopStop.KERNEL_FAULT:
        raise InputError(fault_message(kp, cost, loop.args[0].fault))
    if stop == _loop.LoopStop.INPUT_FAULT:
        _raise_if_ran_away(buf.x, x, t_stop)
        arrays: dict[str, np.ndarray | None] = {
            "A": buf.a, "B": buf.b, "Q": buf.q, "R": buf.r, "N": buf.nm
        }  # fmt: skip
        raise InputError(
            f"at t = {t_stop:.4f} s, x = {buf.x.tolist()}: "
            + input_fault_message(int(detail), arrays).replace(":", "(x):", 1)
        )
    if stop == _loop.LoopStop.WEIGHT_FAULT:
        _raise_if_ran_away(buf.x, x, t_stop)
        raise InputError(f"at t = {t_stop:.4f} s: " + cost.weight_message(int(detail), buf.x))
    if stop == _loop.LoopStop.DIVERGED:
        _raise_if_diverged(out.x, h)
        raise SimulationError(_diverged_message(t_stop, "the estimate is no longer finite"))
    _raise_if_cost_not_finite(out.cost, out.x, h)
    diagnostics = {
        "t": np.arange(samples) * period,
        "iterations": out.iterations,
        "residual": out.residual,
        "solve_time": out.step_time,
        "fallback": out.fallback,
        "warm": out.warm,
    }
    if observer is not None:
        diagnostics["xhat"] = out.xhat
        diagnostics["observer_fallback"] = out.obs_fallback
        diagnostics["observer_time"] = out.obs_time
    extremes: dict[str, tuple[float, float]] = {}
    if plan is not None:
        diagnostics["constraint_blend"] = out.blend
        diagnostics["constraint_infeasible"] = out.kept < lim.levels
        extremes = plan.extremes(loop.args[0], out.x, out.u, w_half, h)
    if mode == _loop.ControlMode.SDRE:
        _report_fallbacks(out.fallback, on_fallback)
    else:
        diagnostics = {}
    w = w_half[::2]
    return SimulationResult(
        t=np.arange(steps + 1) * h,
        x=out.x,
        u=out.u,
        w=w,
        outputs=kp.outputs(out.x, out.u, w),
        cost=out.cost,
        cost_tail=_tail_cost(
            kp,
            cost,
            out.x[-1],
            active=controller.is_feedback,
            period=period if design != "continuous" else None,
        ),  # fmt: skip
        diagnostics=diagnostics,
        dt=h,
        control_rate=float(control_rate),
        bounds={} if plan is None else plan.bounds,
        bound_extremes=extremes,
    )


def _as_disturbance(plant: SDCPlant, disturbance: Disturbance) -> Disturbance:
    """A Road read through the plant's own ``road_input`` where it has more than one
    disturbance and knows how to read a road (the realistic quarter car: d and d')."""
    if isinstance(disturbance, Road) and plant.n_disturbances != 1:
        road_input = getattr(plant, "road_input", None)
        if callable(road_input):
            return road_input(disturbance)  # type: ignore[no-any-return]
    return disturbance


def _raise_if_ran_away(x: np.ndarray, x0: np.ndarray, t: float) -> None:
    """A model fault far from where the run began is the loop's divergence."""
    size = float(np.max(np.abs(x))) if np.all(np.isfinite(x)) else math.inf
    start = float(np.max(np.abs(x0), initial=0.0))
    if size > _DIVERGED_GROWTH * (1.0 + start):
        raise SimulationError(_diverged_message(t, f"the state grew to |x| = {size:.3g} "
                                                   f"(from {start:.3g}), where the model is "
                                                   "no longer finite"))  # fmt: skip


def _diverged_message(t: float, what: str) -> str:
    return (
        f"simulation diverged at t = {t:.4f} s: {what}. If it diverges with more substeps "
        "too, the closed loop is unstable from this initial state: check the fallbacks "
        "(diagnostics['fallback']), the weights, and the plant's stabilizability along the "
        "trajectory (nlqr.check_stabilizability(plant, states))"
    )
