"""nlqr: non-linear quadratic regulation.

State-dependent Riccati equation (SDRE) control with state-dependent weights, solved at
every control sample by the matrix sign function.

The public names below are loaded on first use (PEP 562): ``import nlqr`` imports only
the exceptions, and ``nlqr.simulate`` imports the simulation package (and numba) when it is
first looked up. So ``nlqr --help`` and a command that needs neither SymPy nor CasADi do
not pay for them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from . import _numba_cache  # noqa: F401 - first: checks numba's cache before any kernel loads
from .exceptions import (
    ConfigError,
    IllConditionedError,
    InputError,
    NLQRError,
    NLQRWarning,
    NoStabilizingSolutionError,
    NotConvergedError,
    RiccatiError,
    SimulationError,
)
from .version import __version__

if TYPE_CHECKING:
    from .controllers import (
        ConstraintLayer,
        Controller,
        LQRController,
        Observer,
        PassiveController,
        SDREController,
    )
    from .interop import to_control, to_control_plant
    from .model import (
        FunctionPlant,
        KernelCost,
        KernelPlant,
        Penalty,
        QuadraticCost,
        SDCPlant,
        SymbolicCost,
        SymbolicPlant,
        barrier,
        check_sdc,
        check_stabilizability,
        dead_zone_quartic,
    )
    from .plants import RATTLESPACE_LIMIT, QuarterCar, cw_cost, sdw_cost
    from .riccati import (
        BatchCareSolution,
        CareSolution,
        CareStatus,
        DareSolution,
        care_residual,
        discretize_lq,
        dlqr,
        lqr,
        solve_care,
        solve_care_batch,
        solve_dare,
    )
    from .roads import Bump, ISO8608Road, Pothole, ProfileRoad, Road, Sine, Step
    from .simulation import SimulationResult, simulate


# public name -> the subpackage that defines it (imported on first use)
_LAZY: dict[str, str] = {
    "ConstraintLayer": ".controllers",
    "Controller": ".controllers",
    "LQRController": ".controllers",
    "Observer": ".controllers",
    "PassiveController": ".controllers",
    "SDREController": ".controllers",
    "to_control": ".interop",
    "to_control_plant": ".interop",
    "FunctionPlant": ".model",
    "KernelCost": ".model",
    "KernelPlant": ".model",
    "Penalty": ".model",
    "QuadraticCost": ".model",
    "SDCPlant": ".model",
    "SymbolicCost": ".model",
    "SymbolicPlant": ".model",
    "barrier": ".model",
    "check_sdc": ".model",
    "check_stabilizability": ".model",
    "dead_zone_quartic": ".model",
    "RATTLESPACE_LIMIT": ".plants",
    "QuarterCar": ".plants",
    "cw_cost": ".plants",
    "sdw_cost": ".plants",
    "BatchCareSolution": ".riccati",
    "CareSolution": ".riccati",
    "CareStatus": ".riccati",
    "DareSolution": ".riccati",
    "care_residual": ".riccati",
    "discretize_lq": ".riccati",
    "dlqr": ".riccati",
    "lqr": ".riccati",
    "solve_care": ".riccati",
    "solve_care_batch": ".riccati",
    "solve_dare": ".riccati",
    "Bump": ".roads",
    "ISO8608Road": ".roads",
    "Pothole": ".roads",
    "ProfileRoad": ".roads",
    "Road": ".roads",
    "Sine": ".roads",
    "Step": ".roads",
    "SimulationResult": ".simulation",
    "simulate": ".simulation",
}


__all__ = [
    "RATTLESPACE_LIMIT",
    "BatchCareSolution",
    "Bump",
    "ConstraintLayer",
    "Controller",
    "FunctionPlant",
    "KernelCost",
    "KernelPlant",
    "ISO8608Road",
    "LQRController",
    "Observer",
    "PassiveController",
    "Penalty",
    "Pothole",
    "ProfileRoad",
    "QuadraticCost",
    "QuarterCar",
    "Road",
    "SDCPlant",
    "SDREController",
    "SimulationError",
    "SimulationResult",
    "SymbolicCost",
    "SymbolicPlant",
    "Sine",
    "Step",
    "barrier",
    "check_sdc",
    "check_stabilizability",
    "cw_cost",
    "dead_zone_quartic",
    "sdw_cost",
    "simulate",
    "CareSolution",
    "CareStatus",
    "ConfigError",
    "DareSolution",
    "IllConditionedError",
    "InputError",
    "NLQRError",
    "NLQRWarning",
    "NoStabilizingSolutionError",
    "NotConvergedError",
    "RiccatiError",
    "__version__",
    "care_residual",
    "discretize_lq",
    "dlqr",
    "lqr",
    "solve_care",
    "solve_care_batch",
    "solve_dare",
    "to_control",
    "to_control_plant",
]


_SUBPACKAGES = frozenset(
    {
        "cli",
        "codegen",
        "controllers",
        "experiments",
        "integrate",
        "interop",
        "metrics",
        "model",
        "plants",
        "plotting",
        "riccati",
        "roads",
        "simulation",
        "studies",
    }
)
"""Subpackages reachable as ``nlqr.NAME`` after a bare ``import nlqr``, as before."""


def __getattr__(name: str) -> Any:
    """Import the subpackage behind public name ``name`` on its first use (PEP 562)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
