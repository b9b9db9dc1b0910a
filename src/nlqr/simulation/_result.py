"""The record of one closed-loop simulation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SimulationResult"]


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationResult:
    """Time histories of a closed-loop run, at every integrator step.

    Attributes
    ----------
    t : ndarray, shape (k,)
        Times, s.
    x : ndarray, shape (k, n)
        States.
    u : ndarray, shape (k, m)
        Control applied on [t_i, t_i+1) (zero-order hold of the last sample).
    w : ndarray, shape (k, q)
        Disturbance input (for the quarter car, the road height in m).
    outputs : dict of str to ndarray (k,)
        The plant's named outputs (for the quarter car: body_acceleration in m/s^2,
        rattlespace, tyre_deflection, sprung, unsprung in m, strut_velocity in m/s).
    cost : ndarray, shape (k,)
        Running cost J(t) = integral from 0 to t of L(x, u) = x'Q(x)x + 2x'N(x)u +
        u'R(x)u with the control held, integrated as an extra state of the RK4 steps;
        NaN where no cost was given.
    cost_tail : float
        Estimated cost after the window: x'P x at the final state, with P the CARE
        solution of the frozen final matrices (SDRE; the DARE solution of their exact
        discretization for the sampled-data design), or the Lyapunov value of the
        frozen open loop (passive; infinite if it is unstable). NaN without a cost.
    diagnostics : dict of str to ndarray
        Per control sample: ``t`` (s), ``iterations``, ``residual``, ``solve_time`` (s),
        ``fallback`` (bool) and, for the compiled loop, ``warm`` (bool). With an
        ``observer`` (output feedback), also ``xhat``, shape (k, n): the filter's state
        estimate at every integrator step, as ``x``; ``observer_fallback`` (bool, per
        control sample): the samples whose dual CARE kept the last good filter gain; and
        ``observer_time`` (s, per control sample): the observer step's wall time (dual
        CARE and the filter's integration over the sample; NaN unless ``timed``), with
        ``solve_time`` then the control step alone.
        With a constraint layer (``SDREController(constraints=...)``), also per sample
        ``constraint_blend`` (the layer's theta: 0 where the SDRE input was kept, 1 for
        the backup law) and ``constraint_infeasible`` (bool: a bound of lower priority
        was given up there, :attr:`infeasible_samples`).
    dt : float
        Integrator step, s.
    control_rate : float
        Control sample rate, Hz.
    bounds : dict of str to (float, float)
        With a constraint layer: the bounds it kept, ``{output: (lower, upper)}``.
    bound_extremes : dict of str to (float, float)
        With a constraint layer: the smallest and largest value of each bounded output
        over every RK4 stage of the run (:attr:`bound_violations`).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    w: np.ndarray
    outputs: dict[str, np.ndarray] = field(default_factory=dict)
    cost: np.ndarray
    cost_tail: float = float("nan")
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)
    dt: float
    control_rate: float
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    bound_extremes: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def bound_violations(self) -> dict[str, float]:
        """The largest violation of each bound over every RK4 stage, in the output's
        unit (0 where it held)."""
        return {
            name: max(0.0, lo - self.bound_extremes[name][0], self.bound_extremes[name][1] - hi)
            for name, (lo, hi) in self.bounds.items()
        }

    @property
    def infeasible_samples(self) -> int:
        """Control samples at which the constraint layer could not keep every bound."""
        flags = self.diagnostics.get("constraint_infeasible")
        return 0 if flags is None else int(np.count_nonzero(flags))

    @property
    def fallbacks(self) -> int:
        """Number of control samples at which the controller fell back."""
        fb = self.diagnostics.get("fallback")
        return 0 if fb is None else int(np.count_nonzero(fb))

    @property
    def J(self) -> float:
        """The cost over the simulated window, integral of L(x, u) dt."""
        return float(self.cost[-1])

    @property
    def J_inf(self) -> float:
        """The window cost plus :attr:`cost_tail`: an estimate of the infinite-horizon cost."""
        return float(self.cost[-1] + self.cost_tail)
