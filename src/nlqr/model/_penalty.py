"""Penalty functions for state-dependent weights."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import InputError

__all__ = ["barrier", "dead_zone_quartic"]


def dead_zone_quartic(xi: ArrayLike, theta: float, delta: float) -> np.ndarray:
    r"""The seed's dead-zone quartic penalty psi(xi, theta, delta), eq. (12).

    .. math::

        \psi = ((|\xi| - \theta) / \delta)^4 \text{ for } |\xi| > \theta, \quad 0 \text{ otherwise}

    Parameters
    ----------
    xi : array_like
        Penalized variable, e.g. rattlespace y1 - y2 in m.
    theta : float
        Half-width of the dead zone, same unit as ``xi``; >= 0.
    delta : float
        Distance beyond the dead zone at which psi reaches 1; > 0.

    Returns
    -------
    ndarray
        psi, dimensionless, same shape as ``xi``. It is C^3 (its first three
        derivatives vanish at the dead-zone edge), so it switches on gently.

    Examples
    --------
    >>> dead_zone_quartic([0.01, 0.021, -0.022], 0.02, 0.001)
    array([ 0.,  1., 16.])
    """
    if not theta >= 0:
        raise InputError(f"theta: expected >= 0, found {theta!r}")
    if not delta > 0:
        raise InputError(f"delta: expected > 0, found {delta!r}")
    excess = np.maximum(np.abs(np.asarray(xi, dtype=np.float64)) - theta, 0.0)
    return (excess / delta) ** 4


def barrier(xi: ArrayLike, limit: float) -> np.ndarray:
    r"""A smooth barrier penalty that grows without bound at the travel limit.

    .. math::

        \beta(\xi) = \frac{(\xi / L)^2}{1 - (\xi / L)^2}, \qquad |\xi| < L

    It is analytic inside the limit, behaves like (xi/L)^2 for small xi and tends to
    infinity as ``|xi| -> L``, so the weight it drives dominates just before bottoming
    without a dead-zone edge. Beyond the limit it is capped at 1e12.

    Parameters
    ----------
    xi : array_like
        Penalized variable.
    limit : float
        The limit L (> 0), same unit as ``xi``.

    Examples
    --------
    >>> barrier([0.0, 0.5], 1.0)
    array([0.        , 0.33333333])
    """
    if not limit > 0:
        raise InputError(f"limit: expected > 0, found {limit!r}")
    s = (np.asarray(xi, dtype=np.float64) / limit) ** 2
    with np.errstate(divide="ignore"):
        return np.where(s < 1.0, s / np.maximum(1.0 - s, 1e-12), 1e12)
