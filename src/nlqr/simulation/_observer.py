"""The compiled loop's records of an :class:`~nlqr.Observer`."""

from __future__ import annotations

import numpy as np

from ..controllers import Observer
from ..exceptions import InputError, NLQRError
from ..model import KernelPlant
from . import _loop

__all__ = ["observer_records"]


def observer_records(
    observer: Observer, plant: KernelPlant, samples: int, rate: float, substeps: int = 1
) -> tuple[_loop.LoopObserver, _loop.ObserverBuffers]:
    """The loop's records of ``observer`` for ``samples`` samples at ``rate`` Hz and
    ``substeps`` RK4 steps per sample: its sensors, noise, first gain and coordinates.

    Raises
    ------
    nlqr.InputError
        Sensor rows that do not fit the plant; a filter whose fastest error mode at
        the origin is beyond the RK4 step's stability limit.
    nlqr.RiccatiError
        With ``gain="fixed"``, a dual CARE at the origin without a stabilizing
        solution (the reason is in the message).
    """
    n, m = plant.n_states, plant.n_inputs
    if observer.ma.shape[1] != n:
        raise InputError(
            f"ma: expected {n} columns (the plant's states), found {observer.ma.shape[1]}"
        )
    lo, hi = observer.limits(m)
    rng = np.random.default_rng(observer.seed)
    noise = observer.bias + observer.noise_density * np.sqrt(rate) * rng.standard_normal(
        (samples, observer.p)
    )
    if observer.gain == "fixed":
        gain = observer.fixed_gain(plant)
    else:  # start from the origin's gain, or zero when it has none
        try:
            gain = observer.fixed_gain(plant)
        except NLQRError:
            gain = np.zeros((n, observer.p))
    error = observer.error_matrix(plant, gain)
    observer.check_step(error, 1.0 / (rate * substeps))
    mode = _loop.ObserverMode.SDRE if observer.gain == "sdre" else _loop.ObserverMode.FIXED
    t, tinv, w_z = observer.dual_coordinates(error)
    obs = _loop.LoopObserver(
        mode=int(mode), ma=observer.ma, mx=observer.mx, w=w_z, v=observer.v,
        noise=np.ascontiguousarray(noise), xhat0=observer.xhat0.copy(), gain=gain, t=t,
        tinv=tinv, u_lo=lo, u_hi=hi, held=observer.readings == "held",
    )  # fmt: skip
    return obs, _loop.make_observer_buffers(n, m, observer.p, substeps)
