"""Controllers: passive, fixed-gain LQR and the SDRE controller, and its observer."""

from ._base import Controller
from ._limits import ConstraintLayer
from ._linear import LQRController, PassiveController
from ._observer import RK4_LIMIT, Observer
from ._sdre import DESIGNS, Design, SDREController

__all__ = [
    "DESIGNS",
    "RK4_LIMIT",
    "ConstraintLayer",
    "Controller",
    "Design",
    "LQRController",
    "Observer",
    "PassiveController",
    "SDREController",
]
