"""The compiled SDRE step shared by the Python controller and the compiled loop.

The three steps are inlined into their callers at numba's IR level (``inline="always"``):
called across a compiled-function boundary they cost the SDRE step 0.4 us (6.1 against
5.7 us on the quarter car, measured side by side).

One implementation of the warm start: the guess is the previous samples' solution,
extrapolated along the trajectory, refined by chord steps
(:func:`nlqr.riccati._sign.care_chord_into`; Newton-Kleinman,
:func:`nlqr.riccati._sign.care_newton_into`, above KRONECKER_MAX_N states) and
accepted only with the residual check and the Hurwitz certificate of A - BK; otherwise
the sample is solved cold by the sign method (:func:`nlqr.riccati._sign.care_sign_checked`).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from ..riccati.kernels import DEFAULT_MAX_ITER, DEFAULT_RESIDUAL_TOL, DEFAULT_TOL
from ..riccati.kernels import dare as _dare
from ..riccati.kernels import dense as _dense
from ..riccati.kernels import sign as _sign

__all__ = [
    "DEFAULT_SOLVE",
    "FrozenLQ",
    "PreviewWindow",
    "PreviewWorkspace",
    "SolveOptions",
    "extrapolate_guess",
    "make_preview_workspace",
    "preview_feedforward",
    "preview_feedforward_sampled",
    "sdre_solve",
    "sdre_solve_sampled",
]


class FrozenLQ(NamedTuple):
    """One sample's frozen LQ problem, the arrays the SDRE step solves: A(x) ``a``
    (n, n), B(x) ``b`` (n, m), Q(x) ``q`` (n, n), N(x) ``nm`` (n, m) (zeros for no
    cross term) and R(x) ``r`` (m, m)."""

    a: np.ndarray
    b: np.ndarray
    q: np.ndarray
    nm: np.ndarray
    r: np.ndarray


class SolveOptions(NamedTuple):
    """The SDRE solve's stops: ``tol``, the sign iteration's on the relative change of
    its iterate; ``max_iter``, its largest number of iterations; ``res_tol``, the
    residual check's."""

    tol: float
    max_iter: int
    res_tol: float


DEFAULT_SOLVE = SolveOptions(DEFAULT_TOL, DEFAULT_MAX_ITER, DEFAULT_RESIDUAL_TOL)
"""The stops of :func:`nlqr.solve_care`'s defaults, which every SDRE solve uses."""


class PreviewWindow(NamedTuple):
    """The disturbance the controller knows at a sample: ``w`` (rows, q), one row a
    sample, the row ``start`` this sample's, and ``steps`` rows after it previewed (the
    last one held beyond them)."""

    w: np.ndarray
    start: int
    steps: int


WARM_NEWTON_STEPS = 3
"""Largest number of Newton-Kleinman steps of a warm start before the cold solve (above
KRONECKER_MAX_N states)."""

WARM_CHORD_STEPS = 4
"""Largest number of chord steps of a warm start before the cold solve (up to
KRONECKER_MAX_N states: :func:`nlqr.riccati._sign.care_chord_into`, the Kronecker
operator's LU factors kept in the workspace across samples)."""

WARM_TARGET = 1e-14
"""The warm start's chord steps stop at this relative residual (Newton's steps stop
there too)."""


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def extrapolate_guess(p, p_old, p_older, streak):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Overwrite ``p`` (the last solution) with the guess for the next sample.

    After two good samples in a row the guess is 2 P[k-1] - P[k-2], after three the
    quadratic 3 P[k-1] - 3 P[k-2] + P[k-3] (error of order h^3 in the sample time);
    ``p_old`` and ``p_older`` shift along.
    """
    n = p.shape[0]
    for i in range(n):
        for j in range(n):
            last = p[i, j]
            if streak >= 3:
                p[i, j] = 3.0 * (last - p_old[i, j]) + p_older[i, j]
            elif streak == 2:
                p[i, j] = 2.0 * last - p_old[i, j]
            p_older[i, j] = p_old[i, j]
            p_old[i, j] = last


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sdre_solve(lq, opts, warm, ws, acl, p, k):  # type: ignore[no-untyped-def]  # pragma: no cover
    """One SDRE solve of ``lq`` (:class:`FrozenLQ`) with the stops ``opts``
    (:class:`SolveOptions`): ``(status, detail, iterations or Newton steps, residual,
    warm_used)``; P into ``p`` (n, n), K into ``k`` (m, n), A - BK into ``acl`` (n, n).

    With ``warm`` (``p`` holds the guess) it tries up to :data:`WARM_CHORD_STEPS` chord
    steps (up to KRONECKER_MAX_N states; above, :data:`WARM_NEWTON_STEPS`
    Newton-Kleinman steps), accepted only with the residual check and the Hurwitz
    certificate of A - BK (:func:`nlqr.riccati._sign.closed_loop_certified`);
    otherwise, and always without ``warm``, the sign method.
    ``detail`` is the input-fault code of :func:`nlqr.riccati._sign.input_fault` when
    the status is INVALID_INPUT.
    """
    a, b, q, nm, r = lq
    tol, max_iter, res_tol = opts
    if warm:
        if ws.chord.lu.shape[0] > 0:
            status, steps, res = _sign.care_chord_into(
                a, b, q, r, nm, True, WARM_TARGET, res_tol, WARM_CHORD_STEPS, ws, ws.chord,
                p, k,
            )  # fmt: skip
        else:
            status, steps, res = _sign.care_newton_into(
                a, b, q, r, nm, True, tol, max_iter, res_tol, WARM_NEWTON_STEPS, ws, p, k
            )
        if status == _sign.OK and _sign.closed_loop_certified(a, b, k, p, acl, ws, tol, max_iter):
            return _sign.OK, 0, steps, res, True
    status, detail, it, res, _ = _sign.care_sign_checked(
        a, b, q, r, nm, True, tol, max_iter, res_tol, True, ws, acl, p, k
    )
    return status, detail, it, res, False


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sdre_solve_sampled(lq, period, opts, warm, dws, p, k):  # type: ignore[no-untyped-def]  # pragma: no cover
    """One sampled-data SDRE solve of ``lq`` for a hold of ``period`` s, the same
    arguments and record as :func:`sdre_solve`.

    The frozen (A(x), B(x)) and the weights are discretized exactly for a zero-order
    hold of ``period`` s (Van Loan), and the DARE is solved by doubling
    (:mod:`nlqr.riccati._dare`): the gain is optimal for the held control the loop
    really applies, not for a continuous one. With ``warm`` (``p`` holds the guess),
    up to :data:`WARM_NEWTON_STEPS` Newton-Hewer steps are tried first, accepted only
    with the residual check and the Schur certificate.
    """
    a, b, q, nm, r = lq
    tol, max_iter, res_tol = opts
    detail = _sign.input_fault(a, b, q, r, nm, True)
    if detail != 0:
        return _sign.INVALID_INPUT, detail, 0, np.inf, False
    if not _dense.cholesky_inverse(r, dws.mlow, dws.rinv):
        return _sign.INVALID_INPUT, _sign.R_NOT_PD, 0, np.inf, False
    if not _dare.van_loan(a, b, q, nm, r, period, dws):
        return _sign.INVALID_INPUT, 0, 0, np.inf, False
    if warm:
        status, steps, res = _dare.dare_newton(WARM_NEWTON_STEPS, res_tol, dws, p, k)
        if status == _sign.OK:
            return status, 0, steps, res, True
    status, it, res = _dare.dare_sda(tol, max_iter, res_tol, dws, p, k)
    return status, 0, it, res, False


class PreviewWorkspace(NamedTuple):
    """Work arrays of the preview feed-forwards for n states, m inputs, q disturbances."""

    acl_t: np.ndarray  # (n, n) (A - BK)' T, then balanced (continuous)
    phi_t: np.ndarray  # (n, n) the adjoint's one-sample transition, transposed
    e6: np.ndarray  # (6, n, n) scratch of exp((A - BK)' T)
    epiv: np.ndarray  # (n,) int64
    col: np.ndarray  # (2n,)
    lu: np.ndarray  # (n, n) the tail's matrix, LU-factored
    piv: np.ndarray  # (n,) int64
    pe: np.ndarray  # (n, q) P E (continuous)
    g: np.ndarray  # (n,) the adjoint sum
    g2: np.ndarray  # (n,)
    rinv: np.ndarray  # (m, m)
    low: np.ndarray  # (m, m)
    s: np.ndarray  # (m, m) R (continuous); Rd + Gamma' P Gamma (sampled)
    a_aug: np.ndarray  # (n + 2q, n + 2q) the model with the road's height and slope
    b_aug: np.ndarray  # (n + 2q, m)
    q_aug: np.ndarray  # (n + 2q, n + 2q)
    n_aug: np.ndarray  # (n + 2q, m)
    aws: _dare.DareWorkspace  # its Van Loan discretization
    pg: np.ndarray  # (n, 2q) P G (sampled)
    c: np.ndarray  # (n, 2q) M - K'L (sampled)
    zeta: np.ndarray  # (2q,) the road's height and slope over one hold
    zeta2: np.ndarray  # (2q,) the next hold's


@nb.njit(cache=True, nogil=True)
def make_preview_workspace(n: int, m: int, q: int) -> PreviewWorkspace:  # pragma: no cover
    z = np.zeros
    na = n + 2 * q
    return PreviewWorkspace(
        z((n, n)), z((n, n)), z((6, n, n)), z(n, dtype=np.int64), z(2 * n), z((n, n)),
        z(n, dtype=np.int64), z((n, q)), z(n), z(n), z((m, m)), z((m, m)), z((m, m)),
        z((na, na)), z((na, m)), z((na, na)), z((na, m)), _dare.make_dare_workspace(na, m),
        z((n, 2 * q)), z((n, 2 * q)), z(2 * q), z(2 * q),
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _apply_adjoint(b, lt, zeta, pws, u):  # type: ignore[no-untyped-def]  # pragma: no cover
    """u <- u - S^-1 (B' g + L' zeta) with S = ``pws.s`` and g = ``pws.g`` (n,); the
    first n rows of ``b`` are B. ``lt`` (len(zeta), m) is L' (zero rows for none).
    False when S is not positive definite."""
    n, m = pws.g.shape[0], b.shape[1]
    if not _dense.cholesky_inverse(pws.s, pws.low, pws.rinv):
        return False
    for i in range(m):
        acc = 0.0
        for jj in range(m):
            bg = 0.0
            for s in range(n):
                bg += b[s, jj] * pws.g[s]
            for s in range(zeta.shape[0]):
                bg += lt[s, jj] * zeta[s]
            acc += pws.rinv[i, jj] * bg
        u[i] -= acc
    return True


@nb.njit(cache=True, nogil=True, error_model="numpy")
def preview_feedforward(lq, e, p, k, window, period, pws, u):  # type: ignore[no-untyped-def]  # pragma: no cover
    r"""Subtract the LQ preview feed-forward of the disturbance from ``u`` (m,).

    For x' = Ax + Bu + Ew with the disturbance known over the next ``steps`` samples of
    ``period`` s and held at its last previewed value beyond them, the optimal
    continuous-time control is u = -Kx - R^-1 B' g with the adjoint

    .. math::

        g(t) = \int_0^{T_p} e^{A_{cl}'s} P E w(t + s) \, ds
             + e^{A_{cl}'T_p} (-A_{cl}')^{-1} P E w(t + T_p),
        \quad A_{cl} = A - BK

    (the infinite-horizon LQ regulator with a known disturbance; e.g. A. Hac, "Optimal
    linear preview control of active vehicle suspension", Vehicle System Dynamics
    21(1), 1992, doi:10.1080/00423119208969002). The integral is the trapezoid rule on
    the sample grid, summed by Horner's scheme with exp(A_cl' T), from the frozen
    A(x), B(x), P(x) of this sample (``lq``, :class:`FrozenLQ`; E(x) ``e`` (n, q), P
    ``p``, K ``k``). ``window`` (:class:`PreviewWindow`): ``w[start + j]`` (q,) is the
    previewed disturbance j samples of ``period`` s ahead, for j up to ``steps`` (0:
    the current disturbance, held). Returns False when a factorization fails (then
    ``u`` is unchanged).
    """
    a, b, r = lq.a, lq.b, lq.r
    w_prev, start, steps = window
    n, m = b.shape
    q = e.shape[1]
    lu, acl_t = pws.lu, pws.acl_t
    for i in range(n):
        for j in range(n):
            acc = a[j, i]
            for jj in range(m):
                acc -= b[j, jj] * k[jj, i]
            lu[i, j] = -acc
            acl_t[i, j] = acc * period
    if not _dense.lu_factor(lu, pws.piv)[0]:
        return False
    if steps > 0 and not _dare.expm_into(acl_t, pws.phi_t, pws.e6, pws.epiv, pws.col):
        return False
    _dense.matmul(p, e, pws.pe)
    g, g2 = pws.g, pws.g2
    last = start + steps
    for i in range(n):  # the tail: the road held at its last previewed value
        acc = 0.0
        for jj in range(q):
            acc += pws.pe[i, jj] * w_prev[last, jj]
        g[i] = acc
    _dense.lu_solve(lu, pws.piv, g)
    for j in range(steps, -1, -1):
        c = 0.0 if steps == 0 else (0.5 * period if (j == 0 or j == steps) else period)
        for i in range(n):
            acc = g[i]
            if j < steps:
                acc = 0.0
                for jj in range(n):
                    acc += pws.phi_t[i, jj] * g[jj]
            for jj in range(q):
                acc += c * pws.pe[i, jj] * w_prev[start + j, jj]
            g2[i] = acc
        g[:] = g2
    pws.s[:, :] = r
    return _apply_adjoint(b, pws.n_aug[:0], pws.zeta[:0], pws, u)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _road_over_hold(w_prev, j, last, period, zeta):  # type: ignore[no-untyped-def]  # pragma: no cover
    """zeta <- (w_j, (w_{j+1} - w_j) / h): the road's height and slope over hold j;
    from ``last`` on, the last previewed height, held (slope 0)."""
    q = w_prev.shape[1]
    for i in range(q):
        if j < last:
            zeta[i] = w_prev[j, i]
            zeta[q + i] = (w_prev[j + 1, i] - w_prev[j, i]) / period
        else:
            zeta[i] = w_prev[last, i]
            zeta[q + i] = 0.0


@nb.njit(cache=True, nogil=True, error_model="numpy")
def preview_feedforward_sampled(lq, e, p, k, window, period, pws, u):  # type: ignore[no-untyped-def]  # pragma: no cover
    r"""The exact discrete-time preview feed-forward of the sampled-data design, into ``u``.

    The road is modelled over each hold as linear between the previewed samples,
    w(t_j + s) = w_j + s omega_j, omega_j = (w_{j+1} - w_j) / h, and held at its last
    previewed value beyond them. The frozen model is augmented with zeta = (w, omega):
    x' = Ax + Bu + Ew, w' = omega, omega' = 0, and discretized with the cost for the
    zero-order hold by the same Van Loan routine as the design
    (:func:`nlqr.riccati._dare.van_loan`). That gives the exact one-hold model and cost

    .. math::

        x_{j+1} = \Phi x_j + \Gamma u_j + G \zeta_j, \quad
        \ell_j = [x; u]' \begin{bmatrix} Q_d & N_d \\ N_d' & R_d \end{bmatrix} [x; u]
               + 2 x' M \zeta_j + 2 u' L \zeta_j + \dots

    The cross terms M and L are the road's effect on the cost within the hold. Without
    them, the design would take the tyre force as -k2 y2 instead of k2 (d - y2) for the
    whole hold. Dynamic programming on x'Px + 2 g'x, with the DARE solution P and gain K
    of this sample, then gives

    .. math::

        u_k = -K x_k - S^{-1} (\Gamma' h_0 + L \zeta_0), \quad
        S = R_d + \Gamma' P \Gamma,

        h_j = P G \zeta_j + \Phi_{cl}' h_{j+1} + (M - K'L) \zeta_{j+1}, \quad
        \Phi_{cl} = \Phi - \Gamma K.

    It is summed backwards from the held tail h_N = (I - Phi_cl')^-1 (PG + M - K'L)
    zeta_N (C. F. Van Loan, "Computing integrals involving the matrix exponential",
    IEEE TAC 23(3), 1978, doi:10.1109/TAC.1978.1101743, for the discretization). It is
    the optimum of the frozen linear problem for the held control, the road linear
    between samples, and a cost that does not depend on the road directly. ``steps = 0``
    is the current road, held. The arguments are :func:`preview_feedforward`'s.
    Returns False when a factorization fails (then ``u`` is unchanged).
    """
    a, b, q, nm, r = lq
    w_prev, start, steps = window
    n, m = b.shape
    nq = e.shape[1]
    aa, ba, qa, na_ = pws.a_aug, pws.b_aug, pws.q_aug, pws.n_aug
    for i in range(n):
        for j in range(n):
            aa[i, j] = a[i, j]
            qa[i, j] = q[i, j]
        for j in range(nq):
            aa[i, n + j] = e[i, j]
        for j in range(m):
            ba[i, j] = b[i, j]
            na_[i, j] = nm[i, j]
    for j in range(nq):
        aa[n + j, n + nq + j] = 1.0
    aws = pws.aws
    if not _dare.van_loan(aa, ba, qa, na_, r, period, aws):
        return False
    gam = aws.gam  # rows n: are zero
    for i in range(n):  # phi_t = Phi_cl', lu = I - Phi_cl'
        for j in range(n):
            acc = aws.phi[j, i]
            for jj in range(m):
                acc -= gam[j, jj] * k[jj, i]
            pws.phi_t[i, j] = acc
            pws.lu[i, j] = (1.0 if i == j else 0.0) - acc
    if not _dense.lu_factor(pws.lu, pws.piv)[0]:
        return False
    for i in range(n):  # pg = P G, c = M - K'L with G, M, L blocks of the discretization
        for jj in range(2 * nq):
            acc = 0.0
            for t in range(n):
                acc += p[i, t] * aws.phi[t, n + jj]
            pws.pg[i, jj] = acc
            acc = aws.qd[i, n + jj]
            for t in range(m):
                acc -= k[t, i] * aws.nd[n + jj, t]
            pws.c[i, jj] = acc
    g, g2, zeta, zeta2 = pws.g, pws.g2, pws.zeta, pws.zeta2
    last = start + steps
    _road_over_hold(w_prev, last, last, period, zeta)
    for i in range(n):
        acc = 0.0
        for jj in range(2 * nq):
            acc += (pws.pg[i, jj] + pws.c[i, jj]) * zeta[jj]
        g[i] = acc
    _dense.lu_solve(pws.lu, pws.piv, g)
    for j in range(last - 1, start - 1, -1):
        zeta2[:] = zeta  # the road of hold j + 1
        _road_over_hold(w_prev, j, last, period, zeta)
        for i in range(n):
            acc = 0.0
            for t in range(n):
                acc += pws.phi_t[i, t] * g[t]
            for jj in range(2 * nq):
                acc += pws.pg[i, jj] * zeta[jj] + pws.c[i, jj] * zeta2[jj]
            g2[i] = acc
        g[:] = g2
    for i in range(m):  # S = Rd + Gamma' P Gamma, then u -= S^-1 (Gamma' h_0 + L zeta_0)
        for j in range(m):
            acc = aws.rd[i, j]
            for t in range(n):
                for v in range(n):
                    acc += gam[t, i] * p[t, v] * gam[v, j]
            pws.s[i, j] = acc
    return _apply_adjoint(gam, aws.nd[n:], zeta, pws, u)


def empty_history(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arrays ``(p, p_old, p_older)`` (n, n) for :func:`extrapolate_guess`."""
    return np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
