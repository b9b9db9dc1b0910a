"""
How optimal is SDRE? The audit, at reduced size
===============================================

``nlqr audit --quick``: the cost of each controller on the 11 cm bump against the
optimum of the same cost, computed by CasADi + IPOPT on the same RK4-discretized model
(generated from the SymPy definition) with the same 1 kHz hold, over a 0.3 s window.
The full audit (``nlqr audit``, 3.7 min) and its figures are in :doc:`../theory`.
"""

# %%
from _gallery import out_dir

from nlqr.experiments.audit import quick_config, run_audit
from nlqr.plotting import plot_audit_figures

study = run_audit(quick_config())
plot_audit_figures(study, out_dir("audit"))
print(study.optimality.to_string(index=False))
