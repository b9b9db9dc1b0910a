"""Small dense linear-algebra kernels, compiled with numba, working in place.

These are the building blocks of the sign-function solvers. They write into
caller-provided arrays and allocate nothing, so that a control loop calling them
thousands of times a second creates no garbage. They are written for the small,
dense matrices of control problems (n up to about 100); for large ones LAPACK
would win, and :func:`nlqr.solve_care` with ``method="schur"`` is the route.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_EPS = np.finfo(np.float64).eps

__all__: list[str] = []


@nb.njit(cache=True, nogil=True, error_model="numpy")
def lu_factor(a: np.ndarray, piv: np.ndarray) -> tuple[bool, float]:
    """LU factorization with partial pivoting, in place: P a = L U.

    Returns ``(ok, log|det a|)``. ``ok`` is False when a pivot is zero or below
    ``size * eps`` times the largest entry, i.e. the matrix is numerically singular.
    """
    size = a.shape[0]
    scale = 0.0
    for i in range(size):
        for j in range(size):
            v = abs(a[i, j])
            if v > scale:
                scale = v
    if not (scale > 0.0) or not math.isfinite(scale):
        return False, 0.0
    tiny = size * _EPS * scale
    # log|det| as the log of the pivots' product, kept inside [1e-150, 1e150]: one log
    # per renormalisation instead of one per pivot (20 ns each)
    logdet = 0.0
    prod = 1.0
    for k in range(size):
        p = k
        best = abs(a[k, k])
        for i in range(k + 1, size):
            v = abs(a[i, k])
            if v > best:
                best = v
                p = i
        piv[k] = p
        if best <= tiny:
            return False, 0.0
        if p != k:
            for j in range(size):
                t = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = t
        inv_pivot = 1.0 / a[k, k]
        for i in range(k + 1, size):
            lik = a[i, k] * inv_pivot
            a[i, k] = lik
            if lik != 0.0:
                for j in range(k + 1, size):
                    a[i, j] -= lik * a[k, j]
        if 1e-150 < best < 1e150:
            prod *= best
            if not (1e-150 < prod < 1e150):
                logdet += math.log(prod)
                prod = 1.0
        else:
            logdet += math.log(best)
    return True, logdet + math.log(prod)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def lu_inverse(lu: np.ndarray, piv: np.ndarray, out: np.ndarray) -> None:
    """Inverse from the output of :func:`lu_factor`, written into ``out``."""
    size = lu.shape[0]
    for i in range(size):
        for j in range(size):
            out[i, j] = 0.0
        out[i, i] = 1.0
    for k in range(size):
        p = piv[k]
        if p != k:
            for j in range(size):
                t = out[k, j]
                out[k, j] = out[p, j]
                out[p, j] = t
    # forward substitution with unit lower L
    for i in range(size):
        for k in range(i):
            lik = lu[i, k]
            if lik != 0.0:
                for j in range(size):
                    out[i, j] -= lik * out[k, j]
    # back substitution with U
    for i in range(size - 1, -1, -1):
        for k in range(i + 1, size):
            uik = lu[i, k]
            if uik != 0.0:
                for j in range(size):
                    out[i, j] -= uik * out[k, j]
        inv_d = 1.0 / lu[i, i]
        for j in range(size):
            out[i, j] *= inv_d


@nb.njit(cache=True, nogil=True, error_model="numpy")
def lu_solve(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve ``a x = b`` in place in ``b`` (size,) from the output of :func:`lu_factor`."""
    size = lu.shape[0]
    for k in range(size):
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
    for i in range(size):
        acc = b[i]
        for k in range(i):
            acc -= lu[i, k] * b[k]
        b[i] = acc
    for i in range(size - 1, -1, -1):
        acc = b[i]
        for k in range(i + 1, size):
            acc -= lu[i, k] * b[k]
        b[i] = acc / lu[i, i]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def cholesky(a: np.ndarray, low: np.ndarray) -> bool:
    """The Cholesky factor of a symmetric matrix (its lower triangle read) into ``low``,
    with zeros above the diagonal. Returns False when ``a`` is not (numerically)
    positive definite, the test the Lyapunov certificates need."""
    m = a.shape[0]
    for j in range(m):
        s = a[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not (s > 0.0):
            return False
        d = math.sqrt(s)
        low[j, j] = d
        for i in range(j + 1, m):
            t = a[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / d
        for i in range(j):
            low[i, j] = 0.0
    return True


@nb.njit(cache=True, nogil=True, error_model="numpy")
def cholesky_inverse(a: np.ndarray, low: np.ndarray, out: np.ndarray) -> bool:
    """Inverse of a symmetric positive definite matrix by Cholesky, into ``out``.

    Returns False when ``a`` is not (numerically) positive definite.
    """
    m = a.shape[0]
    if not cholesky(a, low):
        return False
    # out = L^-T L^-1: invert L column by column into out (as L^-1), then form the product
    for i in range(m):
        for j in range(m):
            out[i, j] = 0.0
    for j in range(m):
        out[j, j] = 1.0 / low[j, j]
        for i in range(j + 1, m):
            t = 0.0
            for k in range(j, i):
                t -= low[i, k] * out[k, j]
            out[i, j] = t / low[i, i]
    # out now holds Linv (lower). Overwrite with Linv' Linv using low as scratch.
    for i in range(m):
        for j in range(m):
            low[i, j] = out[i, j]
    for i in range(m):
        for j in range(i, m):
            t = 0.0
            for k in range(j, m):
                t += low[k, i] * low[k, j]
            out[i, j] = t
            out[j, i] = t
    return True


@nb.njit(cache=True, nogil=True, error_model="numpy")
def matmul(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a @ b."""
    p, q = a.shape
    r = b.shape[1]
    for i in range(p):
        for j in range(r):
            out[i, j] = 0.0
        for k in range(q):
            aik = a[i, k]
            if aik != 0.0:
                for j in range(r):
                    out[i, j] += aik * b[k, j]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def matmul_tn(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a.T @ b."""
    q, p = a.shape
    r = b.shape[1]
    for i in range(p):
        for j in range(r):
            out[i, j] = 0.0
    for k in range(q):
        for i in range(p):
            aki = a[k, i]
            if aki != 0.0:
                for j in range(r):
                    out[i, j] += aki * b[k, j]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def frob(a: np.ndarray) -> float:
    """Frobenius norm."""
    s = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            s += a[i, j] * a[i, j]
    return math.sqrt(s)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def norm1(a: np.ndarray) -> float:
    """Matrix 1-norm (largest absolute column sum)."""
    best = 0.0
    for j in range(a.shape[1]):
        s = 0.0
        for i in range(a.shape[0]):
            s += abs(a[i, j])
        if s > best:
            best = s
    return best


@nb.njit(cache=True, nogil=True, error_model="numpy")
def symmetrize(a: np.ndarray) -> None:
    """a <- (a + a') / 2, in place."""
    n = a.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            v = 0.5 * (a[i, j] + a[j, i])
            a[i, j] = v
            a[j, i] = v


@nb.njit(cache=True, nogil=True, error_model="numpy")
def lstsq_qr(m: np.ndarray, rhs: np.ndarray, tau: np.ndarray, out: np.ndarray) -> bool:
    """Least-squares solution of ``m @ out = rhs`` by Householder QR, destroying m and rhs.

    ``m`` is (p, n) with p >= n, ``rhs`` is (p, r), ``out`` is (n, r), ``tau`` is (n,).
    Returns False when ``m`` is numerically rank deficient (a diagonal entry of R below
    ``p * eps`` times the Frobenius norm of m).
    """
    p, n = m.shape
    r = rhs.shape[1]
    tiny = p * _EPS * frob(m)
    if not (tiny > 0.0):
        return False
    for k in range(n):
        # Householder vector for m[k:, k]
        alpha = 0.0
        for i in range(k, p):
            alpha += m[i, k] * m[i, k]
        alpha = math.sqrt(alpha)
        if alpha <= tiny:
            return False
        if m[k, k] > 0.0:
            alpha = -alpha
        v0 = m[k, k] - alpha
        # v = [v0, m[k+1:, k]], beta = 2 / (v'v)
        vtv = v0 * v0
        for i in range(k + 1, p):
            vtv += m[i, k] * m[i, k]
        if vtv == 0.0:
            tau[k] = 0.0
            m[k, k] = alpha
            continue
        beta = 2.0 / vtv
        for j in range(k + 1, n):
            s = v0 * m[k, j]
            for i in range(k + 1, p):
                s += m[i, k] * m[i, j]
            s *= beta
            m[k, j] -= s * v0
            for i in range(k + 1, p):
                m[i, j] -= s * m[i, k]
        for j in range(r):
            s = v0 * rhs[k, j]
            for i in range(k + 1, p):
                s += m[i, k] * rhs[i, j]
            s *= beta
            rhs[k, j] -= s * v0
            for i in range(k + 1, p):
                rhs[i, j] -= s * m[i, k]
        m[k, k] = alpha
        tau[k] = beta
    for j in range(r):
        for i in range(n - 1, -1, -1):
            s = rhs[i, j]
            for k in range(i + 1, n):
                s -= m[i, k] * out[k, j]
            out[i, j] = s / m[i, i]
    return True
