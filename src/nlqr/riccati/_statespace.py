"""python-control systems as arguments: ``lqr(sys, Q, R[, N])`` as python-control takes it.

python-control is an optional extra and is never imported here: a ``StateSpace`` object
can only exist once the caller has imported ``control``, so the check looks the module
up in :data:`sys.modules` and does nothing when it is absent.
"""

from __future__ import annotations

import sys
from typing import Any, NamedTuple

import numpy as np

from ..exceptions import InputError

__all__: list[str] = []


class Problem(NamedTuple):
    """The arguments of a Riccati call once a system has been unpacked."""

    A: Any
    B: Any
    Q: Any
    R: Any
    N: Any
    discrete: bool
    """True for a discrete-time ``StateSpace`` (python-control's ``lqr`` then calls ``dlqr``)."""


def _system_matrices(obj: object) -> tuple[np.ndarray, np.ndarray, bool] | None:
    """``(A, B, discrete)`` of a python-control ``StateSpace``; None for anything else.

    Raises
    ------
    nlqr.InputError
        For another python-control LTI object (a transfer function, say), as
        python-control's ``lqr`` refuses it.
    """
    control = sys.modules.get("control")
    if control is None or not isinstance(obj, control.LTI):
        return None
    if not isinstance(obj, control.StateSpace):
        raise InputError(
            f"sys: expected a state-space system (control.StateSpace), found "
            f"{type(obj).__name__}; convert it with control.ss(sys)"
        )
    A = np.array(obj.A, dtype=np.float64, ndmin=2)
    B = np.array(obj.B, dtype=np.float64, ndmin=2)
    return A, B, bool(control.isdtime(obj, strict=True))


def unpack_system(name: str, A: Any, B: Any, Q: Any, R: Any, N: Any) -> Problem:
    """The arguments of ``name(A, B, Q, R[, N])`` or ``name(sys, Q, R[, N])``.

    With a ``StateSpace`` first, the remaining positional arguments shift left by one, as
    in python-control: ``(sys, Q, R)``, ``(sys, Q, R, N)`` and ``(sys, Q, R, N=N)``.

    Raises
    ------
    nlqr.InputError
        When R is missing, or five positional arguments follow a system.
    """
    matrices = _system_matrices(A)
    usage = f"call {name}(A, B, Q, R[, N]) or {name}(sys, Q, R[, N]) with sys a StateSpace"
    if matrices is None:
        if R is None:
            raise InputError(f"R: expected the input weight (m, m), found None; {usage}")
        return Problem(A, B, Q, R, N, False)
    a, b, discrete = matrices
    if R is None:  # (sys, Q, R) or (sys, Q, R, N=N)
        if Q is None:
            raise InputError(f"R: expected the input weight (m, m), found None; {usage}")
        return Problem(a, b, B, Q, N, discrete)
    if N is not None:
        raise InputError(
            f"N: given twice: {name}(sys, Q, R, N) takes the cross weight as its fourth "
            "argument, and a fifth was passed"
        )
    return Problem(a, b, B, Q, R, discrete)
