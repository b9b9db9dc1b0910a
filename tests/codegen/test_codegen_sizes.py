"""Other sizes than n = 4: n = 2 and n = 8 (2n = 16, where the Newton-Kleinman step's
Lyapunov equation is solved by the sign function instead of the Kronecker system),
checked against scipy's CARE solver, cold and along a warm-started sequence."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import sympy as sp

from nlqr.codegen import CStep, compile_shared, find_compiler, generate_c
from nlqr.model import SymbolicCost, SymbolicPlant

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc)")


def _chain(n_masses: int) -> SymbolicCost:
    """Masses in a row on springs (the wall spring cubic-stiffening), a force on each end."""
    ys = sp.symbols(f"y0:{n_masses}")
    vs = sp.symbols(f"v0:{n_masses}")
    f_in = sp.symbols("F0 F1")
    k, k3, c = sp.symbols("k k3 c", positive=True)
    states, f = [], []
    for i in range(n_masses):
        left = ys[i] - (ys[i - 1] if i > 0 else 0)
        right = (ys[i + 1] if i + 1 < n_masses else 0) - ys[i]
        acc = -k * left + k * right - c * vs[i]
        acc += -k3 * left**3 if i == 0 else 0  # the wall spring stiffens
        acc += f_in[0] if i == 0 else 0
        acc += f_in[1] if i == n_masses - 1 else 0
        states += [ys[i], vs[i]]
        f += [vs[i], acc]
    plant = SymbolicPlant(states=states, inputs=list(f_in), f=f,
                          params={k: 2.0, k3: 1.0, c: 0.1}, name=f"chain{n_masses}")  # fmt: skip
    w = sp.Symbol("w")
    return SymbolicCost(
        plant,
        outputs={"pos": list(ys), "force": list(f_in)},
        weights={"pos": 1.0 + w * ys[0] ** 2, "force": 0.5},
        params={w: 10.0},
        name=f"chain{n_masses}_cost",
    )


def _scipy_u(cost: SymbolicCost, x: np.ndarray) -> np.ndarray:
    A, B = cost.plant.A(x), cost.plant.B(x)
    Q, N, R = cost.matrices(x, A, B)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    return -np.linalg.solve(R, B.T @ P + N.T) @ x


@pytest.mark.parametrize("n_masses", [1, 4])
def test_sizes_against_scipy(tmp_path, n_masses):
    cost = _chain(n_masses)
    code = generate_c(cost, name=f"chain{n_masses}")
    lib = compile_shared(code, tmp_path)
    rng = np.random.default_rng(15)
    n = 2 * n_masses
    cold = CStep(code, lib, warm=False)
    for _ in range(5):
        x = rng.uniform(-1.0, 1.0, n)
        u, diag = cold(x)
        assert diag["status"] == 0
        ref = _scipy_u(cost, x)
        assert np.max(np.abs(u - ref)) <= 1e-7 * max(1.0, np.max(np.abs(ref)))
    warm = CStep(code, lib)
    x0 = rng.uniform(-1.0, 1.0, n)
    used = []
    for s in range(30):  # a smooth path: the warm start takes over
        x = x0 * np.cos(0.05 * s)
        u, diag = warm(x)
        assert diag["status"] == 0
        used.append(diag["warm"])
        ref = _scipy_u(cost, x)
        assert np.max(np.abs(u - ref)) <= 1e-7 * max(1.0, np.max(np.abs(ref)))
    assert sum(used) >= 20
