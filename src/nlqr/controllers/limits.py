"""The constraint layer's records, for the engines of :func:`nlqr.simulate`."""

from ._limits import ConstraintLayer, LimitPlan, no_limits

__all__ = ["ConstraintLayer", "LimitPlan", "no_limits"]
