"""NMPC, the baseline a user would pick instead of SDRE: CasADi + IPOPT at every sample.

At each hold instant the controller solves the finite-horizon problem of the same
model and running cost (with the terminal cost x'Px of the CARE at the origin) by direct
multiple shooting, warm-started from the previous solution shifted by one interval, and
applies the first force. Its prediction model takes one RK4 step per hold interval (the
plant is still simulated with the audit's substeps). Three variants differ in what they
assume about the road over the horizon:

* ``"state"``: nothing (the road is predicted at zero);
* ``"held"``: the current disturbance (the road's height; for a plant that reads the road
  as height and rate, both), held;
* ``"preview"``: the true road ahead (perfect preview).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Literal, NamedTuple

import casadi as ca
import numpy as np

from ...exceptions import InputError
from ...model.casadi import CasadiModel
from ...studies.audit import HoldGrid, interval_function, stage_samples

__all__ = ["NMPC_VARIANTS", "NmpcRun", "run_nmpc"]

NmpcVariant = Literal["state", "held", "preview"]
NMPC_VARIANTS: tuple[NmpcVariant, ...] = ("state", "held", "preview")


class NmpcRun(NamedTuple):
    """A closed-loop NMPC run.

    Attributes
    ----------
    J : float
        Window cost of the run (the audit's interval function, the same sum as nlqr's J).
    u : ndarray (N, m)
        Applied held force, N.
    x : ndarray (N + 1, n)
        States at the hold instants.
    solve_time : ndarray (N,)
        Wall time of each sample's IPOPT solve, s.
    failures : int
        Samples whose solve did not converge (the force of the last iterate is applied).
    """

    J: float
    u: np.ndarray
    x: np.ndarray
    solve_time: np.ndarray
    failures: int


def _predicted_road(
    variant: NmpcVariant, k: int, preview: np.ndarray, w_now: np.ndarray, horizon: int
) -> np.ndarray:
    """The disturbance the horizon problem assumes, laid out as ``preview`` (rows: the
    q disturbances at each RK4 stage of an interval, one column an interval); ``w_now``
    (q,) is the disturbance at the sample."""
    if variant == "state":
        return np.zeros((preview.shape[0], horizon))
    if variant == "held":
        # every stage of every interval: the current value of each disturbance (before
        # 2026-12-22 the first one's value filled every row, wrong where q > 1)
        column = np.tile(w_now, preview.shape[0] // w_now.size)
        return np.repeat(column[:, None], horizon, axis=1)
    return preview[:, k : k + horizon]


def run_nmpc(
    model: CasadiModel,
    grid: HoldGrid,
    road: Callable[[np.ndarray], np.ndarray],
    *,
    variant: NmpcVariant,
    horizon: int,
    terminal_P: np.ndarray | None,
    scales: tuple[np.ndarray, np.ndarray],
    J_scale: float,
    tol: float = 1e-8,
    max_iter: int = 50,
    bounded: bool = False,
) -> NmpcRun:
    """Run NMPC in closed loop over ``grid`` from rest, on the road height ``road``.

    Parameters
    ----------
    model : CasADiModel
        The plant and cost (:func:`nlqr.model._casadi.casadi_model`).
    grid : HoldGrid
        The closed loop's hold grid (the plant is simulated with its substeps).
    road : callable times (k,) -> heights (k,), m
        The true road, e.g. ``Bump(a=0.055).height``.
    variant : {"state", "held", "preview"}
        What the controller assumes about the road over its horizon (module docstring).
    horizon : int
        Prediction horizon, hold intervals (> 0).
    terminal_P : ndarray (n, n) or None
        Terminal weight of the prediction.
    scales : (ndarray (n,), ndarray (m,))
        Variable scales (as for :func:`solve_min_cost`).
    J_scale : float
        Objective scale of each horizon problem (> 0).
    tol, max_iter
        IPOPT's settings per sample.
    bounded : bool
        Constrained NMPC: the cost's hard bounds (``model.bounded``, ``model.lower``,
        ``model.upper``) are path constraints of each horizon problem, at every
        predicted hold instant after the first (the state there, with the input of the
        interval that ends there) and on every input. Default False.

    Returns
    -------
    NmpcRun
    """
    if variant not in NMPC_VARIANTS:
        raise InputError(f"variant: expected one of {', '.join(NMPC_VARIANTS)}, found {variant!r}")
    if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
        raise InputError(f"horizon: expected an integer >= 1 interval, found {horizon!r}")
    n, m, q = model.n_states, model.n_inputs, model.n_disturbances
    plant_step = interval_function(model, grid)
    w_true = stage_samples(road, grid, q)
    pred_grid = HoldGrid(grid.control_rate, 1, grid.intervals + horizon)
    preview = stage_samples(road, pred_grid, q)
    solver, n_var = _horizon_solver(model, pred_grid, horizon, terminal_P, scales, J_scale, tol,
                                    max_iter, bounded=bounded)  # fmt: skip
    b = len(model.bound_names) if bounded else 0
    lbg = np.concatenate([np.zeros(n * horizon), np.tile(model.lower, horizon * (b > 0))])
    ubg = np.concatenate([np.zeros(n * horizon), np.tile(model.upper, horizon * (b > 0))])
    x_scale, u_scale = scales
    x = np.zeros(n)
    xs, us, times = [x.copy()], [], np.zeros(grid.intervals)
    v = np.zeros(n_var)
    lam_g = np.zeros(n * horizon + b * horizon)
    lam_x = np.zeros(n_var)
    failures = 0
    J = 0.0
    for k in range(grid.intervals):
        lbx = np.full(n_var, -np.inf)
        ubx = np.full(n_var, np.inf)
        lbx[:n] = ubx[:n] = x / x_scale
        v[:n] = x / x_scale
        w_pred = _predicted_road(variant, k, preview, w_true[:q, k], horizon)
        start = time.perf_counter()
        sol = solver(x0=v, lam_x0=lam_x, lam_g0=lam_g, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                     p=ca.DM(w_pred).reshape((-1, 1)))  # fmt: skip
        times[k] = time.perf_counter() - start
        if not solver.stats()["success"]:
            failures += 1
        v_opt = np.asarray(sol["x"]).ravel()
        u = v_opt[n * (horizon + 1) : n * (horizon + 1) + m] * u_scale
        x_next, dj, _ = plant_step(x, u, w_true[:, k])
        J += float(dj)
        x = np.asarray(x_next).ravel()
        xs.append(x.copy())
        us.append(u.copy())
        v, lam_x, lam_g = _shift(v_opt, np.asarray(sol["lam_x"]).ravel(),
                                 np.asarray(sol["lam_g"]).ravel(), n, m, horizon, b)  # fmt: skip
    return NmpcRun(J=J, u=np.array(us), x=np.array(xs), solve_time=times, failures=failures)


def _horizon_solver(
    model: CasadiModel,
    grid: HoldGrid,
    horizon: int,
    terminal_P: np.ndarray | None,
    scales: tuple[np.ndarray, np.ndarray],
    J_scale: float,
    tol: float,
    max_iter: int,
    *,
    bounded: bool,
) -> tuple[ca.Function, int]:
    """The horizon NLP, with the predicted road as its parameter (q 3, horizon); with
    ``bounded``, the bounds' path constraints after the dynamics'."""
    n, m, q = model.n_states, model.n_inputs, model.n_disturbances
    step = interval_function(model, HoldGrid(grid.control_rate, 1, horizon))
    x_scale, u_scale = scales
    xs, us = ca.MX.sym("X", n, horizon + 1), ca.MX.sym("U", m, horizon)
    w = ca.MX.sym("W", q * 3, horizon)
    x = ca.diag(ca.DM(x_scale)) @ xs
    u = ca.diag(ca.DM(u_scale)) @ us
    x_next, dj, _ = step.map(horizon)(x[:, :horizon], u, w)
    obj = ca.sum2(dj)
    if terminal_P is not None:
        obj = obj + ca.bilin(ca.DM(terminal_P), x[:, -1], x[:, -1])
    g = ca.reshape((x[:, 1:] - x_next) / ca.repmat(ca.DM(x_scale), 1, horizon), -1, 1)
    if bounded and model.bound_names:
        y = model.bounded.map(horizon)(x[:, 1:], u)
        g = ca.vertcat(g, ca.reshape(y, -1, 1))
    v = ca.veccat(xs, us)
    opts: dict[str, Any] = {
        "ipopt.tol": tol, "ipopt.max_iter": max_iter, "ipopt.print_level": 0,
        "ipopt.sb": "yes", "print_time": False, "show_eval_warnings": False,
        "ipopt.warm_start_init_point": "yes", "expand": True,
    }  # fmt: skip
    nlp: dict[str, Any] = {"x": v, "f": obj / J_scale, "g": g, "p": ca.reshape(w, -1, 1)}
    return ca.nlpsol("nmpc", "ipopt", nlp, opts), v.shape[0]


def _shift(
    v: np.ndarray,
    lam_x: np.ndarray,
    lam_g: np.ndarray,
    n: int,
    m: int,
    horizon: int,
    b: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shift a horizon solution by one interval (the last interval repeated); ``b``
    bound multipliers per interval follow the dynamics'."""
    nx = n * (horizon + 1)
    X = v[:nx].reshape(horizon + 1, n)
    U = v[nx:].reshape(horizon, m)
    X = np.vstack([X[1:], X[-1:]])
    U = np.vstack([U[1:], U[-1:]])
    G = lam_g[: n * horizon].reshape(horizon, n)
    G = np.vstack([G[1:], G[-1:]])
    Gb = lam_g[n * horizon :].reshape(horizon, b)
    Gb = np.vstack([Gb[1:], Gb[-1:]])
    return (
        np.concatenate([X.ravel(), U.ravel()]),
        np.zeros_like(lam_x),
        np.concatenate([G.ravel(), Gb.ravel()]),
    )
