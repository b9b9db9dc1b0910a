"""
The seed's quarter car over a bump
==================================

The study ``nlqr paper`` runs: the passive car, the constant-weight (CW) and the
state-dependent-weight (SDW) SDRE controllers over the seed's bump (eq. 13), compiled
loop at 1 kHz with RK4 at 0.1 ms. Here the 11 cm bump (a = 0.055 m) only; ``nlqr paper``
also runs the 2 cm one and writes ``report.md``.
"""

# %%
# Run the study and draw its figures (numbered in order from 2: with both bumps, as
# ``nlqr paper`` runs them, the 11 cm bump's are the seed's figures 6-9).
from _gallery import REDUCED, out_dir

from nlqr.experiments.paper import PaperConfig, claim_checks, run_paper_study
from nlqr.plotting import plot_paper_figures

config = PaperConfig(bump_a=(0.055,), duration=1.0 if REDUCED else 2.0)
study = run_paper_study(config)
figures = plot_paper_figures(study, out_dir("quarter_car"))

# %%
# The metrics table (``metrics.csv`` of ``nlqr paper``, some of its columns): RMS and peak
# body acceleration (m/s^2), peak rattlespace (m) and whether it exceeds the 55 mm limit,
# the cost over the window and the fallbacks of each controller.
cols = ["controller", "rms_accel", "peak_abs_accel", "peak_abs_rattlespace", "exceeds_limit"]
print(
    study.metrics[[*cols, "cost_J", "sdre_fallbacks"]].to_string(index=False, float_format="%.4g")
)

# %%
# The claims of the seed's section 4 about the 11 cm bump, checked against these runs
# (``report.md``; the 2 cm bump's claims need the other bump, which ``nlqr paper`` runs).
for claim in claim_checks(study):
    if claim.verdict != "not checked":
        print(f"{claim.key}: {claim.verdict}")
