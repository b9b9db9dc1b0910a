"""Output feedback for :class:`~nlqr.SDREController`: sensors and the filter's design."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg

from ..exceptions import InputError
from ..model import KernelPlant
from ..riccati import solve_care

__all__ = ["RK4_LIMIT", "Observer"]

RK4_LIMIT = 2.5
"""Largest ``h |lambda|`` accepted for the filter's fastest error mode (RK4's stability
region ends at 2.785 on the negative real axis; the margin covers the SDRE gain's
change away from the origin)."""


def _fastest(error: np.ndarray) -> float:
    """Largest modulus of the eigenvalues of a filter's error matrix, rad/s."""
    return float(np.max(np.abs(np.linalg.eigvals(error))))


def _matrix(name: str, value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a real array, found {value!r}") from exc
    if shape is not None and arr.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, found {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected finite entries")
    return arr


@dataclass(frozen=True, slots=True, kw_only=True)
class Observer:
    r"""Sensors and a Kalman-Bucy filter whose estimate the SDRE controller uses.

    The p sensors read y = M_a x' + M_x x + b + n(t) from the true plant: a row of
    ``ma`` picks a derivative (an accelerometer on the body of the quarter car is the
    row e_2, y1''), a row of ``mx`` a combination of states (a suspension-deflection
    sensor, y1 - y2). The noise n is white with the given density, band-limited to the
    control rate (a new Gaussian sample of variance density^2 * rate each sample, held),
    and b a constant bias. The filter's model is the plant's design model, A(x), B(x):

    .. math::

        \dot{\hat x} = A(\hat x)\hat x + B(\hat x) u
            + L (y - M_a (A(\hat x)\hat x + B(\hat x) u) - M_x \hat x)

    with L = P C' V^-1, C(x) = M_a A(x) + M_x, and P the solution of the dual CARE
    A P + P A' - P C' V^-1 C P + W = 0: at the estimate at every sample, by the
    compiled sign kernel (``gain="sdre"``), or once at the origin (``gain="fixed"``, a
    steady-state Kalman-Bucy filter of the linearised car). The SDRE filter starts from
    the fixed gain and keeps its last gain at a sample whose dual CARE has no
    stabilizing solution (counted in ``diagnostics["observer_fallback"]``).

    The dual CARE is solved in the coordinates x = T z of ``coordinates`` (default
    T = I): A_z = T^-1 A T, C_z = C T, W_z = T^-1 W T^-T, and L = T L_z. The gain is the
    same in any coordinates in exact arithmetic; the choice matters to the sign
    iteration. On the quarter car with only relative sensors, the absolute level of the
    body, the wheel and the road is known only through the road state's slow leak, so
    in absolute coordinates P is nearly singular (a common-mode variance of about
    (0.1 m)^2 beside deflections known to micrometres) and the iteration fails; in
    relative coordinates (deflection, tyre deflection, road) it converges
    (:func:`nlqr.experiments.suspension.relative_coordinates`).

    Parameters
    ----------
    ma, mx : array_like (p, n)
        Sensor rows on x' and on x.
    w : array_like (n, n)
        Process-noise intensity of the filter's design (symmetric, >= 0).
    v : array_like (p, p)
        Measurement-noise intensity of the design (symmetric, > 0).
    noise_density : array_like (p,)
        True sensor noise densities, sensor unit / sqrt(Hz) (default 0: noise-free).
    bias : array_like (p,)
        True sensor biases, sensor unit (default 0).
    gain : {"sdre", "fixed"}
    xhat0 : array_like (n,), optional
        Initial estimate (default zero).
    seed : int
        Seed of the noise.
    coordinates : array_like (n, n), optional
        T, invertible: the coordinates x = T z in which the dual CARE is solved
        (default the identity). The loop follows T with the exact diagonal scaling that
        balances the filter's error matrix at the origin.
    u_min, u_max : array_like (m,), optional
        Input limits the filter knows: it integrates its model with clip(u, u_min,
        u_max), the force a saturating actuator applies (default unlimited).
    readings : {"stages", "held"}
        When the sensors are read. ``"stages"`` (default): at every RK4 stage of the
        plant's integration over the sample, an idealisation that makes the filter's
        integration as accurate as the plant's. ``"held"``: once per sample, at the
        sample instant, and the reading held over the sample's integration: what an
        ECU does, which samples its sensors with its control (docs/your_own_plant.md).
    """

    ma: Any
    mx: Any
    w: Any
    v: Any
    noise_density: Any = None
    bias: Any = None
    gain: Literal["sdre", "fixed"] = "sdre"
    xhat0: Any = None
    seed: int = 0
    coordinates: Any = None
    u_min: Any = None
    u_max: Any = None
    readings: Literal["stages", "held"] = "stages"
    p: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        ma = _matrix("ma", self.ma)
        if ma.ndim != 2:
            raise InputError(f"ma: expected a (p, n) matrix, found shape {ma.shape}")
        p, n = ma.shape
        object.__setattr__(self, "ma", ma)
        object.__setattr__(self, "mx", _matrix("mx", self.mx, (p, n)))
        object.__setattr__(self, "w", _matrix("w", self.w, (n, n)))
        object.__setattr__(self, "v", _matrix("v", self.v, (p, p)))
        dens = np.zeros(p) if self.noise_density is None else self.noise_density
        object.__setattr__(self, "noise_density", _matrix("noise_density", dens, (p,)))
        bias = np.zeros(p) if self.bias is None else self.bias
        object.__setattr__(self, "bias", _matrix("bias", bias, (p,)))
        x0 = np.zeros(n) if self.xhat0 is None else self.xhat0
        object.__setattr__(self, "xhat0", _matrix("xhat0", x0, (n,)))
        t = np.eye(n) if self.coordinates is None else self.coordinates
        t = _matrix("coordinates", t, (n, n))
        if np.linalg.cond(t) > 1e12:
            raise InputError("coordinates: expected an invertible (n, n) matrix, found a "
                             "singular one")  # fmt: skip
        object.__setattr__(self, "coordinates", t)
        for name in ("u_min", "u_max"):
            value = getattr(self, name)
            if value is not None:
                arr = np.array(value, dtype=np.float64).reshape(-1)
                if arr.size == 0 or np.any(np.isnan(arr)):
                    raise InputError(f"{name}: expected (m,) limits, found {value!r}")
                object.__setattr__(self, name, arr)
        object.__setattr__(self, "p", p)
        if self.readings not in ("stages", "held"):
            raise InputError(f"readings: expected 'stages' or 'held', found {self.readings!r}")
        if self.gain not in ("sdre", "fixed"):
            raise InputError(f"gain: expected 'sdre' or 'fixed', found {self.gain!r}")
        if np.any(self.noise_density < 0):
            raise InputError("noise_density: expected values >= 0")
        try:
            np.linalg.cholesky(0.5 * (self.v + self.v.T))
        except np.linalg.LinAlgError:
            raise InputError("v: expected a positive definite measurement intensity") from None

    def limits(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        lo = np.full(m, -np.inf) if self.u_min is None else np.broadcast_to(self.u_min, m)
        hi = np.full(m, np.inf) if self.u_max is None else np.broadcast_to(self.u_max, m)
        if lo.shape != (m,) or hi.shape != (m,) or np.any(lo > hi):
            raise InputError(f"u_min, u_max: expected ({m},) limits with u_min <= u_max, "
                             f"found {self.u_min!r}, {self.u_max!r}")  # fmt: skip
        return np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)

    def fastest_mode(self, plant: KernelPlant, gain: np.ndarray | None = None) -> float:
        """Largest modulus of the eigenvalues of A - L C at the origin, rad/s.

        The loop integrates the filter with the plant's RK4 steps of h s, stable for
        ``h |lambda|`` up to 2.785 on the negative real axis;
        :func:`nlqr.simulation.observer_records` refuses a
        filter with ``h |lambda|`` > :data:`RK4_LIMIT`. ``gain`` defaults to
        :meth:`fixed_gain`.
        """
        gain = self.fixed_gain(plant) if gain is None else gain
        return _fastest(self.error_matrix(plant, gain))

    def error_matrix(self, plant: KernelPlant, gain: np.ndarray) -> np.ndarray:
        """A - L C (n, n) at the origin: the filter's error dynamics there."""
        a, _ = plant.matrices(np.zeros(plant.n_states))
        return a - gain @ (self.ma @ a + self.mx)

    @staticmethod
    def check_step(error: np.ndarray, h: float) -> None:
        """Refuse a filter whose error matrix ``error`` is too fast for the loop's RK4
        step (:meth:`fastest_mode`)."""
        fastest = _fastest(error)
        if fastest * h > RK4_LIMIT:
            raise InputError(
                f"w, v: the filter's fastest error mode at the origin, |lambda| = "
                f"{fastest:.3g} rad/s, is beyond the RK4 step's stability limit "
                f"{RK4_LIMIT / h:.3g} rad/s (h = {h:.3g} s); raise V (or lower W), or take "
                "more substeps"
            )

    def fixed_gain(self, plant: KernelPlant) -> np.ndarray:
        """L (n, p) of the steady-state Kalman-Bucy filter of the model at the origin.

        The dual CARE is solved by :func:`nlqr.solve_care` (the sign kernel, with its
        symplectic balancing) in the coordinates of ``coordinates``.
        """
        a, _ = plant.matrices(np.zeros(plant.n_states))
        t, tinv, w_z = self.dual_coordinates()
        c = (self.ma @ a + self.mx) @ t
        return t @ solve_care((tinv @ a @ t).T, c.T, w_z, self.v).K.T

    def dual_coordinates(
        self, error: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """T, T^-1 and W_z = T^-1 W T^-T (symmetrized): the dual CARE's coordinates.

        With the filter's error matrix A - L C at the origin (:meth:`error_matrix`), T
        is followed by the diagonal D (powers of 2, so exact) that balances
        T^-1 (A - L C) T (``scipy.linalg.matrix_balance``): x = T D z.
        The warm start's steps solve Lyapunov equations in that matrix; on the
        quarter car in relative coordinates it spans entries from 1e-3 to 1e7, and
        unbalanced, the Kronecker system of the Lyapunov solve had condition 1.5e14 and
        was refused as singular at 44 % of the samples, which then went to the cold
        sign solve; balanced, its condition is 7e5 and 1 sample in 2,000 goes cold.
        """
        t = self.coordinates
        tinv = np.linalg.inv(t)
        if error is not None:
            f = tinv @ error @ t
            _, (scale, _) = scipy.linalg.matrix_balance(f, permute=False, separate=True)
            t = t * scale  # T D
            tinv = tinv / scale[:, None]  # D^-1 T^-1
        w_z = tinv @ self.w @ tinv.T
        return t, tinv, 0.5 * (w_z + w_z.T)
