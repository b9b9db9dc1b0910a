"""The compiled closed loop: SDRE step and RK4 plant integration with no Python in it.

:func:`closed_loop` is the one implementation of the loop. At every control sample
it evaluates the model's kernels (:mod:`nlqr.model._kernels`), solves the CARE with the
same compiled kernel as :func:`nlqr.solve_care` (:func:`nlqr.controllers._kernel.sdre_solve`:
warm start, sign method, residual check, Hurwitz certificate), forms u = -K(x) x and
integrates the plant over the sample with RK4, exactly as :func:`nlqr.simulate` does in
Python. The running cost is integrated as an extra state of the same RK4 steps, so J is
the integral of L(x(t), u) with the force held, not a quadrature over the samples.

Its interface is small named records: :class:`~nlqr.model._abi.KernelAddresses` (the
model's kernels),
:class:`LoopProblem` (parameters, initial state, disturbance), :class:`LoopSettings`,
:class:`LoopBuffers` / :class:`LoopOutput` (all arrays, allocated once before the loop)
and, for output feedback, :class:`LoopObserver` / :class:`ObserverBuffers`.

Output feedback: the controller then sees the estimate of a state-dependent
Kalman-Bucy filter, integrated with the plant in the same RK4 steps. Its sensors read
y = M_a x' + M_x x + noise (an accelerometer is a row of M_a, a deflection sensor a row
of M_x), from the true plant; its model is the design model, so the predicted reading is
M_a (A(xh) xh + B(xh) u) + M_x xh. Its gain L = P C' V^-1, with C(xh) = M_a A(xh) + M_x,
comes from the dual CARE A P + P A' - P C' V^-1 C P + W = 0, solved at every sample by
the same sign kernel as the control CARE (or is held fixed).

The loop is not specialised to a model: it calls the model's kernels through their C
entry points (:mod:`nlqr.model._abi`), so it is compiled once per machine and cached
with the rest of nlqr, and a new model costs only its kernels' compile (seconds). A loop
specialised to each model, with the kernels inlined, had to compile the whole Riccati
machinery again for every model: about two minutes each, and in every process where the
kernels could not be imported.
"""

from __future__ import annotations

from enum import IntEnum
from functools import partial
from typing import Any, NamedTuple

import numba as nb
import numpy as np

from ..controllers.kernels import (
    WARM_NEWTON_STEPS,
    FrozenLQ,
    PreviewWindow,
    SolveOptions,
    extrapolate_guess,
    limit_input,
    make_preview_workspace,
    preview_feedforward,
    preview_feedforward_sampled,
    sdre_solve,
    sdre_solve_sampled,
)
from ..integrate import RK4_WORK_ROWS, compiled_rk4_stepper
from ..model import KernelCost, KernelPlant
from ..model.abi import (
    addresses_for,
    call_dist,
    call_rhs,
    call_running,
    call_sdc,
    call_weights,
    for_run,
    kernel_fault,
)
from ..riccati.kernels import CHORD_STEPS, CHORD_TARGET
from ..riccati.kernels import dare as _dare
from ..riccati.kernels import dense as _dense
from ..riccati.kernels import sign as _sign
from ._clock import monotonic

__all__ = [
    "ControlMode",
    "Design",
    "LoopBuffers",
    "LoopObserver",
    "LoopOutput",
    "LoopProblem",
    "LoopSettings",
    "LoopStop",
    "ObserverBuffers",
    "ObserverMode",
    "closed_loop",
    "loop_for",
    "make_buffers",
    "make_observer_buffers",
    "make_output",
    "no_observer",
]


class LoopStop(IntEnum):
    """How the loop ended: the stop code :func:`closed_loop` returns."""

    COMPLETED = 0
    """Every sample ran."""
    INPUT_FAULT = 1
    """The CARE kernel's input check failed (``detail``: its code, non-finite A(x) or
    weights, R(x) not positive definite)."""
    WEIGHT_FAULT = 2
    """A weight was negative or not finite (``detail`` - 1: the output)."""
    DIVERGED = 3
    """The state was no longer finite."""
    KERNEL_FAULT = 4
    """A hand-written kernel raised, or returned a non-finite running cost."""


class Design(IntEnum):
    """The SDRE design (``design=`` of :class:`~nlqr.SDREController`)."""

    CONTINUOUS = 0
    """The seed's: the CARE of the model frozen at the sample."""
    SAMPLED = 1
    """The exact sampled-data design of the hold: Van Loan, then the DARE."""
    SAMPLED_MIDPOINT = 2
    """:attr:`SAMPLED`, re-solved with the model frozen half a hold ahead."""
    SAMPLED_TRAPEZOID = 3
    """:attr:`SAMPLED` of the model averaged over the hold's two ends."""


class ControlMode(IntEnum):
    """What the controller of the loop is."""

    PASSIVE = 0
    """u = 0 (the run is still scored with the cost)."""
    SDRE = 1
    """u = -K(x) x, the LQ problem solved at every sample."""
    FIXED_GAIN = 2
    """u = -K x with the constant K of :attr:`LoopProblem.gain` (an LQR controller)."""


class ObserverMode(IntEnum):
    """What the controller sees."""

    NONE = 0
    """The state (full-state feedback)."""
    SDRE = 1
    """The estimate of the SDRE Kalman-Bucy filter (the dual CARE at every sample)."""
    FIXED = 2
    """The estimate of a fixed-gain filter."""


class LoopProblem(NamedTuple):
    """What is simulated.

    ``pp`` (plant parameters), ``cp`` (cost parameters), ``x0`` (n,), ``w_half``
    (2 steps + 1, q): the disturbance at every half step, where RK4 evaluates it, and
    ``w_preview`` (samples + preview steps + 1, q): the disturbance the preview sees at
    the sample times (the true one, possibly with noise; without a preview, the current
    one where the constraint layer reads it), and ``gain`` (m, n): the gain
    of :attr:`ControlMode.FIXED_GAIN` (zeros otherwise).
    """

    pp: np.ndarray
    cp: np.ndarray
    x0: np.ndarray
    w_half: np.ndarray
    w_preview: np.ndarray
    gain: np.ndarray


class LoopSettings(NamedTuple):
    """How: RK4 step ``h`` (s), ``substeps`` per sample, ``control`` (a
    :class:`ControlMode`), ``design`` (a :class:`Design`; the sampled designs discretize
    over the hold of ``substeps * h`` s), ``warm`` (warm start), ``timed`` (record step
    times), ``preview`` (the road feed-forward is on), ``preview_steps`` (samples of road
    preview; 0: the current road, held), and the SDRE solve's stops ``solve`` (a
    :class:`~nlqr.controllers.kernels.SolveOptions`)."""

    h: float
    substeps: int
    control: int
    design: int
    warm: bool
    timed: bool
    preview: bool
    preview_steps: int
    solve: SolveOptions


class LoopBuffers(NamedTuple):
    """Work arrays, allocated once (:func:`make_buffers`)."""

    a: np.ndarray  # (n, n) A(x)
    b: np.ndarray  # (n, m) B(x)
    q: np.ndarray  # (n, n) Q(x)
    nm: np.ndarray  # (n, m) N(x)
    r: np.ndarray  # (m, m) R(x)
    acl: np.ndarray  # (n, n) A - BK
    p: np.ndarray  # (n, n) P, then the next guess
    p_old: np.ndarray  # (n, n) P one sample back
    p_older: np.ndarray  # (n, n) P two samples back
    k: np.ndarray  # (m, n) K of this sample
    k_last: np.ndarray  # (m, n) the last good K
    u: np.ndarray  # (m,)
    x: np.ndarray  # (n,)
    rk: np.ndarray  # (RK4_WORK_ROWS, n) the RK4 step's stages (plant and prediction)
    tbuf: np.ndarray  # (2,) int64, the clock's struct timespec
    ws: Any  # the CARE kernel's Workspace
    dws: Any  # the sampled-data design's DareWorkspace
    e: np.ndarray  # (n, q) E(x)
    pws: Any  # the preview's PreviewWorkspace
    xm: np.ndarray  # (n,) the state predicted half a hold (midpoint) or a hold ahead
    wm: np.ndarray  # (q,) the disturbance of that prediction
    u0: np.ndarray  # (m,) the control of that prediction
    a0: np.ndarray  # (n, n) A(x), B(x), Q(x), N(x), R(x) at the sample's own state,
    b0: np.ndarray  # (n, m)   kept for the hold average (trapezoid)
    q0: np.ndarray  # (n, n)
    nm0: np.ndarray  # (n, m)
    r0: np.ndarray  # (m, m)


class LoopOutput(NamedTuple):
    """Histories: ``x`` (steps + 1, n), ``u`` (steps + 1, m), ``cost`` (steps + 1,) the
    running cost integral; per sample ``iterations``, ``residual``, ``fallback``,
    ``warm`` and ``step_time`` (s, the control step; NaN untimed); ``xhat``
    (steps + 1, n) the estimate with output feedback (else (1, n), unused); per sample
    ``obs_fallback`` (the dual CARE had no stabilizing solution; the last gain was
    kept) and ``obs_time`` (s, the observer step: dual CARE and the filter's
    integration over the sample; NaN untimed or without an observer); with the
    constraint layer, per sample ``blend`` (its theta, 0: the SDRE input kept) and
    ``kept`` (the priority level it kept; the layer's ``levels``: every bound)."""

    x: np.ndarray
    u: np.ndarray
    cost: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    fallback: np.ndarray
    warm: np.ndarray
    step_time: np.ndarray
    xhat: np.ndarray
    obs_fallback: np.ndarray
    obs_time: np.ndarray
    blend: np.ndarray
    kept: np.ndarray


class LoopObserver(NamedTuple):
    """Output feedback: ``mode`` (an :class:`ObserverMode`),
    the sensor rows ``ma`` and ``mx`` (p, n), the filter's noise intensities ``w`` (n, n)
    and ``v`` (p, p), the sensor noise and bias at each sample ``noise`` (samples, p),
    held over the sample, the initial estimate ``xhat0`` (n,) and the gain ``gain`` (n, p)
    (the fixed gain; the SDRE filter overwrites it, starting from it). The dual CARE is
    solved in the coordinates x = T z: ``t`` (n, n) is T, ``tinv`` its inverse, and
    ``w`` is given in those coordinates (T^-1 W T^-T). ``u_lo``, ``u_hi`` (m,): the
    input limits the filter knows (it integrates its model with clip(u, u_lo, u_hi)).
    ``held``: the sensors are read once, at the sample instant, and the reading held
    over the sample (else at every RK4 stage of the plant's integration)."""

    mode: int
    ma: np.ndarray
    mx: np.ndarray
    w: np.ndarray
    v: np.ndarray
    noise: np.ndarray
    xhat0: np.ndarray
    gain: np.ndarray
    t: np.ndarray
    tinv: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    held: bool


class ObserverBuffers(NamedTuple):
    """Work arrays of the observer (:func:`make_observer_buffers`)."""

    xh: np.ndarray  # (n,) the estimate
    at: np.ndarray  # (n, n) A(xh)'
    ct: np.ndarray  # (n, p) C(xh)'
    zn: np.ndarray  # (n, p) zero cross term
    kt: np.ndarray  # (p, n) the dual gain, L'
    po: np.ndarray  # (n, n) the dual CARE's solution
    acl: np.ndarray  # (n, n)
    oa: np.ndarray  # (n, n) A at an observer stage
    ob: np.ndarray  # (n, m) B at an observer stage
    rk: np.ndarray  # (RK4_WORK_ROWS, n) the filter's RK4 stages
    y: np.ndarray  # (p,) reading
    ws: Any  # the dual CARE's Workspace (n, p)
    uf: np.ndarray  # (m,) the input the filter integrates, clip(u, u_lo, u_hi)
    tmp: np.ndarray  # (n, n) T^-1 A, then scratch
    sx: np.ndarray  # (4 substeps, n) the plant's state at each RK4 stage of a sample
    sd: np.ndarray  # (4 substeps, n) and its derivative there
    tb: np.ndarray  # (2,) int64, the clock's struct timespec
    solved: np.ndarray  # (1,) bool: the last sample's dual CARE was solved (po holds it)
    sq: np.ndarray  # (n, n) scratch of the certificate
    chord: Any  # the warm start's Lyapunov operator (riccati._sign.ChordFactors)


def make_observer_buffers(n: int, m: int, p: int, substeps: int = 1) -> ObserverBuffers:
    """Observer work arrays for n states, m inputs, p sensors and ``substeps`` RK4
    steps per sample."""
    z = np.zeros
    return ObserverBuffers(
        xh=z(n),
        at=z((n, n)),
        ct=z((n, p)),
        zn=z((n, p)),
        kt=z((p, n)),
        po=z((n, n)),
        acl=z((n, n)),
        oa=z((n, n)),
        ob=z((n, m)),
        rk=z((RK4_WORK_ROWS, n)),
        y=z(p),
        ws=_sign.make_workspace(n, p),
        uf=z(m),
        tmp=z((n, n)),
        sx=z((4 * substeps, n)),
        sd=z((4 * substeps, n)),
        tb=z(2, dtype=np.int64),
        solved=z(1, dtype=np.bool_),
        sq=z((n, n)),
        chord=_sign.make_chord_factors(n),
    )


def no_observer(n: int, m: int) -> tuple[LoopObserver, ObserverBuffers]:
    """The records of a full-state-feedback run (one sensor, never read)."""
    z = np.zeros
    obs = LoopObserver(
        mode=int(ObserverMode.NONE),
        ma=z((1, n)),
        mx=z((1, n)),
        w=z((n, n)),
        v=z((1, 1)),
        noise=z((1, 1)),
        xhat0=z(n),
        gain=z((n, 1)),
        t=np.eye(n),
        tinv=np.eye(n),
        u_lo=np.full(m, -np.inf),
        u_hi=np.full(m, np.inf),
        held=False,
    )
    return obs, make_observer_buffers(n, m, 1)


def make_buffers(n: int, m: int, q: int) -> LoopBuffers:
    """Work arrays for a plant with n states, m inputs and q disturbances."""
    z = np.zeros
    return LoopBuffers(
        a=z((n, n)),
        b=z((n, m)),
        q=z((n, n)),
        nm=z((n, m)),
        r=z((m, m)),
        acl=z((n, n)),
        p=z((n, n)),
        p_old=z((n, n)),
        p_older=z((n, n)),
        k=z((m, n)),
        k_last=z((m, n)),
        u=z(m),
        x=z(n),
        rk=z((RK4_WORK_ROWS, n)),
        tbuf=z(2, dtype=np.int64),
        ws=_sign.make_workspace(n, m),
        dws=_dare.make_dare_workspace(n, m),
        e=z((n, q)),
        pws=make_preview_workspace(n, m, q),
        xm=z(n),
        wm=z(q),
        u0=z(m),
        a0=z((n, n)),
        b0=z((n, m)),
        q0=z((n, n)),
        nm0=z((n, m)),
        r0=z((m, m)),
    )


def make_output(
    n: int, m: int, samples: int, substeps: int, *, observed: bool = False
) -> LoopOutput:
    """Output arrays for ``samples`` control samples of ``substeps`` RK4 steps."""
    steps = samples * substeps
    return LoopOutput(
        x=np.full((steps + 1, n), np.nan),
        u=np.zeros((steps + 1, m)),
        cost=np.full(steps + 1, np.nan),
        iterations=np.zeros(samples, dtype=np.int64),
        residual=np.full(samples, np.nan),
        fallback=np.zeros(samples, dtype=np.bool_),
        warm=np.zeros(samples, dtype=np.bool_),
        step_time=np.full(samples, np.nan),
        xhat=np.full((steps + 1 if observed else 1, n), np.nan),
        obs_fallback=np.zeros(samples, dtype=np.bool_),
        obs_time=np.full(samples, np.nan),
        blend=np.zeros(samples),
        kept=np.zeros(samples, dtype=np.int64),
    )


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _plant_stage(ctx, stage, t, x, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The plant's x' and running cost at an RK4 stage of step ``j``, with the input
    ``u`` held and the disturbance of that stage (``w_half`` at t, t + h/2, t + h)."""
    kern, problem, u, j = ctx
    pp = problem.pp
    call_rhs(kern, t, x, u, problem.w_half[2 * j + (stage + 1) // 2], pp, out)
    return call_running(kern, x, u, pp, problem.cp)


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _plant_stage_recorded(ctx, stage, t, x, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`_plant_stage` that also keeps the plant's state and derivative at the stage
    (row ``row + stage`` of ``ob.sx`` and ``ob.sd``): the readings of the filter's
    integration over the sample (:func:`_observer_sample`)."""
    kern, problem, u, j, ob, row = ctx
    cost = _plant_stage((kern, problem, u, j), stage, t, x, out)
    for i in range(x.shape[0]):
        ob.sx[row + stage, i] = x[i]
        ob.sd[row + stage, i] = out[i]
    return cost


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _predicted_stage(ctx, stage, t, x, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The plant's x' with the prediction's input ``u0`` and disturbance ``wm``, held."""
    kern, pp, u0, wm = ctx
    call_rhs(kern, t, x, u0, wm, pp, out)
    return 0.0


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _observer_stage(ctx, stage, t, z, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The filter's xh' at an RK4 stage, read from the plant's recorded stage ``row +
    stage`` (:func:`_plant_stage_recorded`), or with held readings from the sample
    instant's (row 0) at every stage."""
    kern, pp, obs, ob, uf, s, row = ctx
    r = 0 if obs.held else row + stage
    _observer_rhs((kern, pp), obs, ob, z, uf, (ob.sd[r], ob.sx[r]), s, out)
    return 0.0


_plant_step = compiled_rk4_stepper(_plant_stage)
_plant_step_recorded = compiled_rk4_stepper(_plant_stage_recorded)
_predicted_step = compiled_rk4_stepper(_predicted_stage)
_observer_step = compiled_rk4_stepper(_observer_stage)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def closed_loop(kern, problem, settings, buf, out, obs, ob, lim):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Run the closed loop into ``out``; returns ``(stop, sample, detail)``.

    ``kern`` holds the addresses of the model's kernels
    (:class:`~nlqr.model._abi.KernelAddresses`); ``obs`` and ``ob`` the observer
    (:class:`LoopObserver`, :class:`ObserverBuffers`; mode :attr:`ObserverMode.NONE`
    for full-state feedback); ``lim`` the constraint layer
    (:class:`~nlqr.controllers.kernels.LimitRecords`, inactive without one). The loop
    is compiled once for every model and cached with nlqr.

    ``stop`` is a :class:`LoopStop`: :attr:`~LoopStop.COMPLETED`, or the reason the loop
    stopped at ``sample``, with ``detail`` its code (for :attr:`~LoopStop.KERNEL_FAULT`,
    :func:`~nlqr.model.abi.kernel_fault`, with the record in ``kern.fault``). A sample
    whose CARE has no usable solution is not a stop: it holds the last good gain and is
    marked in ``fallback``.

    The paths most runs do not take (:func:`_hold_average`, :func:`_refreeze`, the
    observer's :func:`_observer_gain` and :func:`_observer_sample`, the constraint
    layer) are functions of their own, called, not inlined: LLVM's time on one function
    grows faster than its size, and inlined they made this function's compile most of a
    fresh machine's first run (docs/measurements.md). The SDRE solve and the plant's
    RK4 step, at every sample, are inlined.
    """
    n = buf.x.shape[0]
    m = buf.u.shape[0]
    h = settings.h
    sub = settings.substeps
    samples = out.iterations.shape[0]
    x, u = buf.x, buf.u
    pp, cp = problem.pp, problem.cp
    lq = FrozenLQ(buf.a, buf.b, buf.q, buf.nm, buf.r)  # each sample's, written in place
    sdre = settings.control == ControlMode.SDRE
    sampled = settings.design != Design.CONTINUOUS
    midpoint = settings.design == Design.SAMPLED_MIDPOINT
    trapezoid = settings.design == Design.SAMPLED_TRAPEZOID
    for i in range(n):
        x[i] = problem.x0[i]
        out.x[0, i] = x[i]
    out.cost[0] = 0.0
    cost = 0.0
    have_last = settings.control == ControlMode.FIXED_GAIN
    if have_last:
        buf.k_last[:, :] = problem.gain
    streak = 0  # consecutive samples solved
    observed = obs.mode != ObserverMode.NONE
    xc = ob.xh if observed else x  # what the controller sees
    if observed:
        for i in range(n):
            ob.xh[i] = obs.xhat0[i]
            out.xhat[0, i] = ob.xh[i]
    for s in range(samples):
        for i in range(n):
            if not np.isfinite(x[i]) or not np.isfinite(xc[i]):
                return LoopStop.DIVERGED, s, 0
        t_start = monotonic(buf.tbuf) if settings.timed else 0.0
        call_sdc(kern, xc, pp, buf.a, buf.b)
        code = call_weights(kern, xc, pp, cp, buf.a, buf.b, buf.q, buf.nm, buf.r)
        if kernel_fault(kern) != 0:
            return LoopStop.KERNEL_FAULT, s, kernel_fault(kern)
        if code != 0:
            return LoopStop.WEIGHT_FAULT, s, code
        status = _sign.OK
        if sdre:
            warm = settings.warm and streak >= 1
            if warm:
                extrapolate_guess(buf.p, buf.p_old, buf.p_older, streak)
            averaged = False  # the trapezoid: the hold predicted with the last good gain
            if trapezoid and have_last:
                averaged = _hold_average(kern, problem, settings, buf, xc, s, buf.k_last)
            if sampled:
                status, detail, it, res, used = sdre_solve_sampled(
                    lq, sub * h, settings.solve, warm, buf.dws, buf.p, buf.k
                )
            else:
                status, detail, it, res, used = sdre_solve(
                    lq, settings.solve, warm, buf.ws, buf.acl, buf.p, buf.k
                )
            if status == _sign.INVALID_INPUT:
                return LoopStop.INPUT_FAULT, s, detail
            out.warm[s] = used
            if status == _sign.OK and (midpoint or (trapezoid and not averaged)):
                # the trapezoid without an earlier gain to predict the hold with (the
                # first sample, or the last prediction failed): predict with this
                # sample's, and solve again
                status, it, res = _refreeze(kern, problem, settings, buf, xc, s, it, res)
            if status == _sign.OK:
                buf.k_last[:, :] = buf.k
                have_last = True
                streak += 1
                out.iterations[s] = it
                out.residual[s] = res
            else:
                out.fallback[s] = True
                streak = 0
                if not have_last:
                    buf.k_last[:, :] = 0.0
        if settings.control == ControlMode.PASSIVE:
            u[:] = 0.0
        else:
            for i in range(m):
                acc = 0.0
                for j in range(n):
                    acc -= buf.k_last[i, j] * xc[j]
                u[i] = acc
        if sdre and settings.preview and status == _sign.OK:
            call_dist(kern, xc, pp, buf.e)
            window = PreviewWindow(problem.w_preview, s, settings.preview_steps)
            if sampled:
                preview_feedforward_sampled(lq, buf.e, buf.p, buf.k, window, sub * h, buf.pws, u)
            else:
                preview_feedforward(lq, buf.e, buf.p, buf.k, window, sub * h, buf.pws, u)
        if lim.active:
            steps = settings.preview_steps if settings.preview else -1
            theta, level = limit_input(kern, pp, lim, xc, u, problem.w_preview, s, steps)
            out.blend[s] = theta
            out.kept[s] = level
        if settings.timed:
            out.step_time[s] = monotonic(buf.tbuf) - t_start
        for j in range(s * sub, (s + 1) * sub):
            if observed:
                ctx = (kern, problem, u, j, ob, 4 * (j - s * sub))
                cost += _plant_step_recorded(ctx, j * h, h, x, buf.rk)
            else:
                cost += _plant_step((kern, problem, u, j), j * h, h, x, buf.rk)
            for i in range(n):
                out.x[j + 1, i] = x[i]
            out.u[j, :] = u
            out.cost[j + 1] = cost
        if observed:
            # the observer step, after the sample: the dual CARE at the estimate the
            # controller used (A(xh) is in buf.a), then the filter over the sample
            # with the readings taken at the plant's RK4 stages
            t_obs = monotonic(ob.tb) if settings.timed else 0.0
            if midpoint or trapezoid:  # buf.a holds another state's A
                call_sdc(kern, xc, pp, buf.a, buf.b)
            if obs.mode == ObserverMode.SDRE:
                out.obs_fallback[s] = not _observer_gain(obs, ob, buf.a, settings)
            _observer_sample(kern, pp, obs, ob, u, s, settings, out)
            if settings.timed:
                out.obs_time[s] = monotonic(ob.tb) - t_obs
        if kernel_fault(kern) != 0:
            return LoopStop.KERNEL_FAULT, s, kernel_fault(kern)
    out.u[out.u.shape[0] - 1, :] = u
    return LoopStop.COMPLETED, samples, 0


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _predict(kern, problem, settings, buf, x, s, k, span):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The state ``span`` s ahead of ``x`` at sample ``s`` into ``buf.xm``, by one RK4 step
    of the plant's own right-hand side with the control u0 = -k x held and the
    disturbance the controller knows (the previewed one at sample ``s``, or zero).
    Returns whether it is finite."""
    n = x.shape[0]
    m = buf.u.shape[0]
    xm, wm, u0 = buf.xm, buf.wm, buf.u0
    for i in range(wm.shape[0]):
        wm[i] = problem.w_preview[s, i] if settings.preview else 0.0
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc -= k[i, j] * x[j]
        u0[i] = acc
    for i in range(n):
        xm[i] = x[i]
    t = s * settings.substeps * settings.h
    _predicted_step((kern, problem.pp, u0, wm), t, span, xm, buf.rk)
    for i in range(n):
        if not np.isfinite(xm[i]):
            return False
    return True


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _refreeze(kern, problem, settings, buf, x, s, it, res):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Re-solve the sampled-data design with the model frozen where the hold spends its
    time, warm-started from this sample's first solution; ``(status, iterations,
    residual)`` of the two solves together (a failed re-solve is a failed sample).
    ``x`` is the state the controller sees (the observer's estimate, where there is
    one), ``s`` the sample.

    * The midpoint design: the state half a hold ahead is predicted (:func:`_predict`)
      with this sample's first control u0 = -K x, and the model and weights are frozen
      there. On the quarter car's cubic damper that matters when the strut velocity
      changes within 1 ms.
    * The trapezoid design, where no earlier gain predicts the hold (the first sample,
      or the last prediction failed): the model averaged over the hold predicted with
      this sample's gain (:func:`_hold_average`; the model at ``x`` is in ``buf.a`` ...
      ``buf.r``).

    The resulting gain is applied to the state the controller sees.
    """
    if settings.design == Design.SAMPLED_MIDPOINT:
        period = settings.substeps * settings.h
        if not _predict(kern, problem, settings, buf, x, s, buf.k, 0.5 * period):
            return _sign.NOT_CONVERGED, it, res
        call_sdc(kern, buf.xm, problem.pp, buf.a, buf.b)
        if call_weights(kern, buf.xm, problem.pp, problem.cp, buf.a, buf.b, buf.q, buf.nm,
                        buf.r) != 0:  # fmt: skip
            return _sign.NOT_CONVERGED, it, res
    elif not _hold_average(kern, problem, settings, buf, x, s, buf.k):
        return _sign.NOT_CONVERGED, it, res
    status, _, it2, res2, _ = sdre_solve_sampled(
        FrozenLQ(buf.a, buf.b, buf.q, buf.nm, buf.r), settings.substeps * settings.h,
        settings.solve, True, buf.dws, buf.p, buf.k,
    )  # fmt: skip
    return status, it + it2, res2


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _hold_average(kern, problem, settings, buf, x, s, k):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The trapezoid design's model: A, B, Q, N, R averaged over the hold's two ends.

    ``buf.a`` ... ``buf.r`` hold the model at ``x`` (sample ``s``'s state); the state
    one hold ahead is predicted (:func:`_predict`) with u0 = -k x, and the model there
    is averaged with it, (M(x) + M(x ahead)) / 2, into ``buf.a`` ... ``buf.r``: the
    trapezoid rule for the model the hold passes through, where the midpoint design
    takes the midpoint rule. On the quarter car's cubic damper the midpoint rule
    misses the optimum by 7.9 % from the hardest state of the 11 cm bump, the trapezoid
    by 1.6 % (docs/theory.md). Returns False, with the model at ``x`` left in place,
    when the prediction is not finite or a weight there is faulty.
    """
    period = settings.substeps * settings.h
    if not _predict(kern, problem, settings, buf, x, s, k, period):
        return False
    buf.a0[:, :] = buf.a
    buf.b0[:, :] = buf.b
    buf.q0[:, :] = buf.q
    buf.nm0[:, :] = buf.nm
    buf.r0[:, :] = buf.r
    call_sdc(kern, buf.xm, problem.pp, buf.a, buf.b)
    code = call_weights(kern, buf.xm, problem.pp, problem.cp, buf.a, buf.b, buf.q, buf.nm,
                        buf.r)  # fmt: skip
    ok = code == 0
    _average_into(buf.a, buf.a0, ok)
    _average_into(buf.b, buf.b0, ok)
    _average_into(buf.q, buf.q0, ok)
    _average_into(buf.nm, buf.nm0, ok)
    _average_into(buf.r, buf.r0, ok)
    return ok


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _average_into(out, own, ok):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``out`` <- (own + out) / 2 when ``ok``, else ``own``."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = 0.5 * (own[i, j] + out[i, j]) if ok else own[i, j]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _observer_gain(obs, ob, a, settings):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """L = P C' V^-1 from the dual CARE at the estimate (A(xh) in ``a``), solved in the
    coordinates x = T z: A_z = T^-1 A T, C_z = C T, and L = T L_z. Warm-started
    (``settings.warm``) from the last sample's solution: up to :data:`CHORD_STEPS` chord
    steps (:func:`nlqr.riccati._sign.care_chord_into`; above KRONECKER_MAX_N states,
    WARM_NEWTON_STEPS Newton-Kleinman steps), accepted with the residual check and a
    Lyapunov certificate of the closed loop (:func:`_lyapunov_certificate`); otherwise,
    and cold, the control CARE's solve (sign method, residual check, Hurwitz certificate
    by a sign iteration).
    Returns whether the sample had a stabilizing solution; without one the last gain is
    kept."""
    n = a.shape[0]
    p = obs.ma.shape[0]
    tmp = ob.tmp
    for i in range(n):  # T^-1 A
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += obs.tinv[i, k] * a[k, j]
            tmp[i, j] = acc
    for i in range(n):  # at = (T^-1 A T)'
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += tmp[i, k] * obs.t[k, j]
            ob.at[j, i] = acc
    for r in range(p):  # C = M_a A + M_x, then ct = (C T)'
        for j in range(n):
            acc = obs.mx[r, j]
            for k in range(n):
                acc += obs.ma[r, k] * a[k, j]
            tmp[0, j] = acc
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += tmp[0, k] * obs.t[k, j]
            ob.ct[j, r] = acc
    status = _sign.NOT_CONVERGED
    if settings.warm and ob.solved[0]:
        if ob.chord.lu.shape[0] > 0:
            status, _, _ = _sign.care_chord_into(
                ob.at, ob.ct, obs.w, obs.v, ob.zn, True, CHORD_TARGET, settings.solve.res_tol,
                CHORD_STEPS, ob.ws, ob.chord, ob.po, ob.kt,
            )  # fmt: skip
        else:
            status, _, _ = _sign.care_newton_into(
                ob.at, ob.ct, obs.w, obs.v, ob.zn, True, settings.solve.tol,
                settings.solve.max_iter, settings.solve.res_tol, WARM_NEWTON_STEPS, ob.ws, ob.po,
                ob.kt,
            )  # fmt: skip
        if status == _sign.OK and not _lyapunov_certificate(ob):
            status = _sign.NOT_CONVERGED
    if status != _sign.OK:
        status, _, _, _, _ = sdre_solve(
            FrozenLQ(ob.at, ob.ct, obs.w, ob.zn, obs.v),
            settings.solve, False, ob.ws, ob.acl, ob.po, ob.kt,
        )  # fmt: skip
    ob.solved[0] = status == _sign.OK
    if status != _sign.OK:
        return False
    for i in range(n):
        for r in range(p):
            acc = 0.0
            for k in range(n):
                acc += obs.t[i, k] * ob.kt[r, k]
            obs.gain[i, r] = acc
    return True


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _lyapunov_certificate(ob):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Whether the dual solution P (``ob.po``) proves its closed loop Hurwitz: with
    F = A_z' - C_z' L_z' (``ob.at - ob.ct ob.kt``), P > 0 and F'P + PF < 0 (both by
    Cholesky) give a Lyapunov function x'Px of x' = Fx, and F has the eigenvalues of
    A_z - L_z C_z. Two Cholesky factorizations of size n instead of the sign iteration of
    the general certificate, which on the quarter car's filter (modes from -0.1 to
    -1.3e4 rad/s) needed many iterations. Sufficient, not necessary: False sends the
    sample to the full solve."""
    n = ob.po.shape[0]
    p = ob.kt.shape[0]
    f, m, pp = ob.acl, ob.tmp, ob.po
    for i in range(n):
        for j in range(n):
            acc = ob.at[i, j]
            for r in range(p):
                acc -= ob.ct[i, r] * ob.kt[r, j]
            f[i, j] = acc
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += f[k, i] * pp[k, j] + pp[i, k] * f[k, j]
            m[i, j] = -acc
    return _dense.cholesky(pp, ob.sq) and _dense.cholesky(m, ob.sq)


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _observer_rhs(model, obs, ob, z, u, reading, s, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The filter's xh' at estimate ``z`` of sample ``s``, with the reading
    ``(dx, xs)`` of the true plant at ``xs`` whose derivative is ``dx``:
    A(z) z + B(z) u + L (y - M_a (A(z) z + B(z) u) - M_x z). ``model`` is the pair
    (kernel addresses, parameter values)."""
    kern, pp = model
    dx, xs = reading
    n = z.shape[0]
    m = u.shape[0]
    p = obs.ma.shape[0]
    call_sdc(kern, z, pp, ob.oa, ob.ob)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += ob.oa[i, j] * z[j]
        for k in range(m):
            acc += ob.ob[i, k] * u[k]
        out[i] = acc
    for r in range(p):
        acc = obs.noise[s, r]
        for j in range(n):
            acc += obs.ma[r, j] * (dx[j] - out[j]) + obs.mx[r, j] * (xs[j] - z[j])
        ob.y[r] = acc  # the innovation
    for i in range(n):
        acc = 0.0
        for r in range(p):
            acc += obs.gain[i, r] * ob.y[r]
        out[i] += acc


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _observer_sample(kern, pp, obs, ob, u, s, settings, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The filter over sample ``s``: ``settings.substeps`` RK4 steps of ``settings.h``,
    in the same stages as the plant's (:func:`_plant_stage_recorded`), each stage's
    reading from the plant's state and derivative at that stage; the input is
    clip(u, u_lo, u_hi). Writes the estimate after each step into ``out.xhat``."""
    n = ob.xh.shape[0]
    uf = ob.uf
    for k in range(uf.shape[0]):
        uf[k] = min(max(u[k], obs.u_lo[k]), obs.u_hi[k])
    xh = ob.xh
    sub, h = settings.substeps, settings.h
    for jj in range(sub):
        j = s * sub + jj
        _observer_step((kern, pp, obs, ob, uf, s, 4 * jj), j * h, h, xh, ob.rk)
        for i in range(n):
            out.xhat[j + 1, i] = xh[i]


# -- the loop of a model ----------------------------------------------------------------


def loop_for(plant: KernelPlant, cost: KernelCost) -> partial[Any]:
    """The loop ``(problem, settings, buffers, out, observer, observer buffers, limits)
    -> (stop, sample, detail)`` of a model: :func:`closed_loop` with the model's kernel addresses
    and a fault record of its own (``loop_for(...).args[0].fault``)."""
    return partial(closed_loop, for_run(addresses_for(plant, cost)))
