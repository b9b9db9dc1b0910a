"""Closed-loop simulation with a zero-order hold (Python and compiled); the result record."""

from ._observer import Observer
from ._result import SimulationResult
from ._simulate import simulate, simulate_compiled

__all__ = ["Observer", "SimulationResult", "simulate", "simulate_compiled"]
