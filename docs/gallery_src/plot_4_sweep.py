"""
A parameter sweep of the cart-pole
==================================

``nlqr sweep`` over the cart-pole runner ``CART_POLE`` of ``examples/cart_pole.py``
(initial angle, angle weight, control rate), then ``nlqr plot-sweep``'s figures. The
full sweep is ``examples/cart_pole_sweep.toml`` (72 runs of 10 s); this one is smaller:
3 x 2 x 2 runs of 10 s (2 x 2 x 1 in CI), on one worker process.
"""

# %%
# The config, written as TOML would be, and validated before anything runs.
import tempfile

from _gallery import REDUCED, out_dir

from nlqr.experiments import read_sweep, resolve_runner
from nlqr.experiments.sweep import format_plan, parse_config, plan, run_sweep
from nlqr.plotting import plot_sweep

angles = "[0.3, 1.2]" if REDUCED else "[0.3, 0.8, 1.2]"
rates = "[100.0]" if REDUCED else "[100.0, 200.0]"
config = parse_config(
    f"""
runner = "cart_pole:CART_POLE"
[study]
name = "gallery-cart-pole"
design = "grid"
[run]
duration = 10.0
[grid]
theta0 = {angles}
angle_weight = [0.0, 100.0]
control_rate = {rates}
[execution]
workers = 1
"""
)
print(format_plan(plan(config)))

# %%
# Run it (the results are a Parquet dataset with a checksummed manifest) and plot it.
out = tempfile.mkdtemp(prefix="nlqr-gallery-sweep-")
summary = run_sweep(config, out, progress=False)
df = read_sweep(out)
print(df[["theta0", "angle_weight", "control_rate", "success", "settling_time"]])
figures = plot_sweep(df, out_dir("sweep"), runner=resolve_runner(config.runner))
