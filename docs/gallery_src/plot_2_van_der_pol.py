"""
Van der Pol oscillator with a state-dependent control weight
=============================================================

A plant written only with the public API, as a Python-only
:class:`~nlqr.FunctionPlant` (``examples/van_der_pol.py``): x1' = x2,
x2' = -x1 + mu (1 - x1^2) x2 + u, SDC form A(x) = [[0, 1], [-1, mu (1 - x1^2)]], with
the control weight R(x) = 1 + x1^2. The open loop is a limit cycle; SDRE brings the
state from (3, 0) to the origin.
"""

# %%
import van_der_pol
from _gallery import out_dir

van_der_pol.main(str(out_dir("van_der_pol")))
