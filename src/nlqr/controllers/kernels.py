"""The compiled SDRE step, for the compiled closed loop (:mod:`nlqr.simulation`).

The same ``numba.njit`` functions :class:`nlqr.SDREController` calls, one
implementation for both paths (see :mod:`nlqr.controllers._kernel`): the SDRE solve,
continuous (:func:`sdre_solve`) or sampled-data (:func:`sdre_solve_sampled`) of a
sample's frozen problem (:class:`FrozenLQ`, with the stops :class:`SolveOptions`), its warm
start (:func:`extrapolate_guess`, :data:`WARM_NEWTON_STEPS`) and the road preview
feed-forwards (:func:`preview_feedforward`, :func:`preview_feedforward_sampled`, of the
disturbance the controller knows, :class:`PreviewWindow`).
"""

from ._kernel import (
    DEFAULT_SOLVE,
    WARM_CHORD_STEPS,
    WARM_NEWTON_STEPS,
    WARM_TARGET,
    FrozenLQ,
    PreviewWindow,
    SolveOptions,
    extrapolate_guess,
    make_preview_workspace,
    preview_feedforward,
    preview_feedforward_sampled,
    sdre_solve,
    sdre_solve_sampled,
)
from ._limit_kernel import LimitRecords, limit_input, stage_extremes

__all__ = [
    "DEFAULT_SOLVE",
    "FrozenLQ",
    "LimitRecords",
    "PreviewWindow",
    "SolveOptions",
    "WARM_CHORD_STEPS",
    "WARM_NEWTON_STEPS",
    "WARM_TARGET",
    "extrapolate_guess",
    "limit_input",
    "make_preview_workspace",
    "preview_feedforward",
    "preview_feedforward_sampled",
    "sdre_solve",
    "sdre_solve_sampled",
    "stage_extremes",
]
