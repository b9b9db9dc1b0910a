"""The constraint layer's compiled step: a backup-trajectory safety filter on the input.

One implementation for both engines: the compiled loop (:mod:`nlqr.simulation._loop`)
calls :func:`limit_input` after the SDRE step, and the Python engine's
:class:`~nlqr.SDREController` calls the same function from Python.

The method (Gurriet et al. 2020, "A scalable safety critical control framework for
nonlinear systems", IEEE Access 8; the blend of Singletary et al. 2019): a candidate
input u0 is **safe** when the plant's own dynamics f (the kernel ``rhs``, its actuator
limit and tyre included), with u0 held over the next sample and a stabilizing
*backup* law u_b(x) = clip(-K_b x) after it, keeps every bounded output inside its
bounds at every RK4 stage over a horizon of ``horizon`` samples. The applied input is
u(theta) = (1 - theta) u_nom + theta u_b(x) with the least theta in [0, 1] that is safe:
theta = 0 (the SDRE input unchanged) where it is safe, else the root of the rollout's
worst bound margin g(theta), by the Illinois variant of false position on the bracket
[0, 1] (for a linear model with one active bound g is affine in theta near the root,
so the first step lands on it). Where even the backup is not safe, the bound of
lowest priority is dropped and the search repeated with the backup law of the bounds
left; where none is safe, the blend whose rollout crosses the first-priority bounds
latest is applied. Such samples are *infeasible*, counted by the level of priority kept.

What it proves: if the disturbance the rollout assumes is the plant's, the rollout's
step is the run's and the horizon ends where the backup keeps the bounds for ever, the
bounds hold at every sample that was not infeasible (the previous sample's rollout is a
safe candidate at the next). A road it did not preview, a coarser step and the finite
horizon are not covered; the run's largest violation over every RK4 stage is reported
(:func:`stage_extremes`).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from ..integrate import compiled_rk4_stepper
from ..model.abi import call_rhs

__all__ = ["LimitRecords", "limit_input", "stage_extremes"]


class LimitRecords(NamedTuple):
    """The constraint layer of a run: its bounds, backup law and work arrays.

    ``active``: the layer runs. The bounded outputs z = C x + D u (``c`` (nb, n), ``d``
    (nb, m)) with ``lower``, ``upper`` (nb,) (+-inf for an open end), ``scale`` (nb,)
    (the margins are in units of it) and ``rank`` (nb,) (the priority: a bound of rank r
    is kept while r < the level, ``levels`` the number of ranks). The input bounds
    ``u_lo``, ``u_hi`` (m,) clip every input. The backup gains ``backup`` (levels, m,
    n), one for the bounds kept at each level (row ``level - 1``), the
    rollout's ``horizon`` (samples), ``substeps`` per sample of step ``h`` (s),
    ``iterations`` (the root search's limit) and ``tol`` (its stop, in margin units).
    The rest is scratch.
    """

    active: bool
    c: np.ndarray
    d: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    scale: np.ndarray
    rank: np.ndarray
    levels: int
    u_lo: np.ndarray
    u_hi: np.ndarray
    backup: np.ndarray
    horizon: int
    substeps: int
    h: float
    period: float
    extrapolate: bool
    iterations: int
    tol: float
    xr: np.ndarray  # (n,) the rollout's state
    ur: np.ndarray  # (m,) the rollout's input
    un: np.ndarray  # (m,) the nominal input, clipped
    ub: np.ndarray  # (m,) the backup input at the sample's state
    wr: np.ndarray  # (q,) the rollout's disturbance
    rk: np.ndarray  # (RK4_WORK_ROWS, n)
    worst: np.ndarray  # (1,) the rollout's worst margin (> 0: a bound is crossed)
    first: np.ndarray  # (1,) the time of the rollout's first crossing (s; inf: none)
    zlo: np.ndarray  # (nb,) the smallest value of each output (stage_extremes)
    zhi: np.ndarray  # (nb,) the largest


@nb.njit(nogil=True, error_model="numpy")
def _output(lim, i, x, u):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Bounded output ``i`` at (x, u): c_i x + d_i u."""
    z = 0.0
    for j in range(x.shape[0]):
        z += lim.c[i, j] * x[j]
    for j in range(u.shape[0]):
        z += lim.d[i, j] * u[j]
    return z


@nb.njit(nogil=True, error_model="numpy")
def _track(lim, level, x, u):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Raise ``lim.worst[0]`` to the largest scaled crossing at (x, u) of the bounds kept
    at ``level``; a non-finite state is an infinite crossing."""
    worst = lim.worst[0]
    for i in range(lim.c.shape[0]):
        if lim.rank[i] >= level:
            continue
        z = _output(lim, i, x, u)
        g = max(z - lim.upper[i], lim.lower[i] - z) / lim.scale[i]
        if not g <= worst:  # NaN counts as crossed
            worst = g if np.isfinite(g) else np.inf
    lim.worst[0] = worst


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _model_stage(ctx, stage, t, x, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The plant's x' = f(t, x, u, w) at a rollout stage, with the rollout's input and
    disturbance held; the stage state is checked against the bounds first."""
    kern, pp, lim, level = ctx
    _track(lim, level, x, lim.ur)
    call_rhs(kern, t, x, lim.ur, lim.wr, pp, out)
    return 0.0


_model_step = compiled_rk4_stepper(_model_stage)


@nb.njit(nogil=True, error_model="numpy")
def _backup_into(lim, level, x, u):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """u <- clip(-K_b x, u_lo, u_hi), with the backup law of the bounds kept at
    ``level``."""
    for i in range(u.shape[0]):
        acc = 0.0
        for j in range(x.shape[0]):
            acc -= lim.backup[level - 1, i, j] * x[j]
        u[i] = min(max(acc, lim.u_lo[i]), lim.u_hi[i])


@nb.njit(nogil=True, error_model="numpy")
def _margin(kern, pp, lim, x, u0, known, level):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The worst scaled crossing of the rollout from ``x`` (<= 0: safe): ``u0`` held over
    the next sample (``lim.substeps`` RK4 steps), then the backup law, held over each
    of ``lim.horizon`` steps of ``lim.h`` s. The disturbance is what the controller
    knows of it, ``known = (w_preview, s, preview_steps)``: with a preview,
    ``w_preview`` row ``s`` onwards, at the sample times, held beyond ``preview_steps``
    samples (0: the current disturbance, held); without (``preview_steps`` < 0), the
    current disturbance, row ``s``, held, or with ``lim.extrapolate`` its rate of
    change over the last sample (from row ``s - 1``) extrapolated linearly."""
    w_preview, s, preview_steps = known
    n = x.shape[0]
    for i in range(n):
        lim.xr[i] = x[i]
    for i in range(u0.shape[0]):
        lim.ur[i] = u0[i]
    for i in range(lim.wr.shape[0]):
        lim.wr[i] = w_preview[s, i]
    lim.worst[0] = -np.inf
    ctx = (kern, pp, lim, level)
    lim.first[0] = np.inf
    h0 = lim.period / lim.substeps
    for _ in range(lim.substeps):
        _model_step(ctx, 0.0, h0, lim.xr, lim.rk)
    t = lim.period
    for _ in range(lim.horizon):
        if lim.worst[0] > 0.0 and lim.first[0] == np.inf:
            lim.first[0] = t
        if lim.worst[0] == np.inf:
            return np.inf
        _backup_into(lim, level, lim.xr, lim.ur)
        if preview_steps >= 0:
            row = s + min(int(t / lim.period + 0.5), preview_steps)
            for i in range(lim.wr.shape[0]):
                lim.wr[i] = w_preview[row, i]
        elif s > 0 and lim.extrapolate:  # no preview: the last rate of change, extrapolated
            slope = t / lim.period
            for i in range(lim.wr.shape[0]):
                lim.wr[i] = w_preview[s, i] + slope * (w_preview[s, i] - w_preview[s - 1, i])
        _model_step(ctx, t, lim.h, lim.xr, lim.rk)
        t += lim.h
    _track(lim, level, lim.xr, lim.ur)
    if lim.worst[0] > 0.0 and lim.first[0] == np.inf:
        lim.first[0] = t
    return lim.worst[0]


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _blend_into(lim, theta, u):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """u <- (1 - theta) u_nom + theta u_b."""
    for i in range(u.shape[0]):
        u[i] = (1.0 - theta) * lim.un[i] + theta * lim.ub[i]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def limit_input(kern, pp, lim, x, u, w_preview, s, preview_steps):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Replace the nominal input ``u`` (m,) at state ``x`` by the least modified safe
    one; returns ``(theta, level)``: the blend towards the backup (0: ``u`` unchanged
    but for the input bounds) and the priority level kept (``lim.levels``: every bound;
    less: the sample was infeasible for the bounds of rank >= level; 0: for every
    bound, and ``u`` is the blend whose rollout crosses the first-priority bounds
    latest).

    ``kern``: the model's kernel addresses; ``pp``: its parameters; ``w_preview``,
    ``s`` and ``preview_steps``: the disturbance the controller knows (see
    :func:`_margin`).
    """
    known = (w_preview, s, preview_steps)
    for i in range(u.shape[0]):
        lim.un[i] = min(max(u[i], lim.u_lo[i]), lim.u_hi[i])
    level = lim.levels
    g0 = g1 = 0.0
    while level > 0:
        g0 = _margin(kern, pp, lim, x, lim.un, known, level)
        if g0 <= 0.0:
            _blend_into(lim, 0.0, u)
            return 0.0, level
        _backup_into(lim, level, x, lim.ub)
        g1 = _margin(kern, pp, lim, x, lim.ub, known, level)
        if g1 <= 0.0:
            break
        level -= 1  # give up the bounds of the lowest priority left
    if level == 0:
        _backup_into(lim, level + 1, x, lim.ub)  # level 1, as a run-time value (see below)
        return _latest_crossing(kern, pp, lim, x, u, known), 0
    lo, hi, glo, ghi = 0.0, 1.0, g0, g1
    side = 0
    for _ in range(lim.iterations):
        theta = (lo * ghi - hi * glo) / (ghi - glo)
        if not lo < theta < hi:
            theta = 0.5 * (lo + hi)
        _blend_into(lim, theta, u)
        g = _margin(kern, pp, lim, x, u, known, level)
        if g <= 0.0:
            hi, ghi = theta, g
            if side == 1:
                glo *= 0.5
            side = 1
            if g >= -lim.tol:
                break
        else:
            lo, glo = theta, g
            if side == -1:
                ghi *= 0.5
            side = -1
        if hi - lo <= 1e-12:
            break
    _blend_into(lim, hi, u)
    return hi, level


@nb.njit(nogil=True, error_model="numpy")
def _latest_crossing(kern, pp, lim, x, u, known):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The infeasible sample's input: of theta = 0, 1/8, ..., 1, the blend whose rollout
    crosses the bounds of the first priority level latest (ties: the larger theta, the
    nearer the backup law), into ``u``; returns its theta. The bounds of lower priority
    are given up first, by ranking the candidates on the highest-priority bounds
    alone."""
    best, best_t = 0.0, -1.0
    # level 1 as a run-time value: a literal 1 would make numba compile _margin again
    first = min(lim.levels, 1)
    for k in range(9):
        theta = k / 8.0
        _blend_into(lim, theta, u)
        _margin(kern, pp, lim, x, u, known, first)
        t = lim.first[0]
        if t >= best_t:
            best, best_t = theta, t
    _blend_into(lim, best, u)
    return best


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _extremes_at(lim, x, u):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Fold the bounded outputs at (x, u) into ``lim.zlo`` and ``lim.zhi``."""
    for i in range(lim.c.shape[0]):
        z = _output(lim, i, x, u)
        lim.zlo[i] = min(lim.zlo[i], z)
        lim.zhi[i] = max(lim.zhi[i], z)


@nb.njit(nogil=True, error_model="numpy", inline="always")
def _plant_stage(ctx, stage, t, x, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The plant's x' at an RK4 stage (as the compiled loop evaluates it), after the
    stage's outputs are folded into ``lim.zlo`` / ``lim.zhi``."""
    kern, pp, lim, u, w_half, j = ctx
    _extremes_at(lim, x, u)
    call_rhs(kern, t, x, u, w_half[2 * j + (stage + 1) // 2], pp, out)
    return 0.0


_plant_step = compiled_rk4_stepper(_plant_stage)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stage_extremes(kern, pp, lim, xs, us, w_half, h):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The smallest and largest value of each bounded output over every RK4 stage of a
    run, into ``lim.zlo`` and ``lim.zhi``: each recorded step ``xs[j]`` (steps + 1, n),
    with its input ``us[j]``, is stepped again by the plant's RK4 step (the same
    arithmetic as the run's), which visits the step's four stage states."""
    lim.zlo[:] = np.inf
    lim.zhi[:] = -np.inf
    for j in range(xs.shape[0] - 1):
        lim.xr[:] = xs[j]
        _plant_step((kern, pp, lim, us[j], w_half, j), j * h, h, lim.xr, lim.rk)
    last = xs.shape[0] - 1
    _extremes_at(lim, xs[last], us[last])
