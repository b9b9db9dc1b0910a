"""Interoperation with other control libraries: python-control (an optional extra)."""

from ._control import to_control, to_control_plant

__all__ = ["to_control", "to_control_plant"]
