"""examples/hard_limits.py: the constraint layer's study against the constrained optimum,
with the issue's conditions checked on the numbers the same run computes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_hard_limits_study(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("hard_limits", EXAMPLES / "hard_limits.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    table = module.main(tmp_path, nmpc_horizon=20).set_index("controller")
    for name in ("hard_limits.csv", "hard_limits.md", "hard_limits.png"):
        assert (tmp_path / name).stat().st_size > 0
    layered = table.loc["SDW + layer, 200 ms preview"]
    assert layered["travel violation (mm)"] == 0.0  # at every RK4 stage
    assert layered["largest abs rattlespace (mm)"] <= 55.0
    assert layered["peak / optimum's"] <= 1.3  # against the optimum of the same run
    free = table.loc["SDW, 200 ms preview"]
    assert free["largest abs rattlespace (mm)"] > 55.0  # the bound binds
    optimum = table.loc["constrained optimum (least peak, 0.3 s)"]
    assert optimum["largest abs rattlespace (mm)"] <= 55.0 * (1 + 1e-6)
    # the constrained NMPC (a short horizon here): a step of IPOPT against the layer's
    nmpc = table.loc["constrained NMPC, 20 ms preview (IPOPT)"]
    assert nmpc["step p50 (us)"] > 10 * layered["step p50 (us)"]
    # the priority changes what is kept: travel first keeps the travel bound
    travel_first = table.loc["SDW + layer, preview, travel first"]
    wheel_first = table.loc["SDW + layer, preview, wheel first"]
    assert travel_first["travel violation (mm)"] == 0.0
    assert wheel_first["largest tyre-load ratio"] < travel_first["largest tyre-load ratio"]
    # ISO 8608 roads, no preview: the comfort of classes B and C at 20 m/s within 10 %
    # of the unconstrained SDW's, and no bound crossed on classes A-C
    roads = module.iso_rows(tmp_path, duration=3.0).set_index(["class", "speed (m/s)"])
    for road_class in "BC":
        assert roads.loc[(road_class, 20.0), "comfort, layer / SDW"] <= 1.10
    assert (roads.loc[["A", "B", "C"], "layer: travel violation (mm)"] == 0.0).all()
    assert (tmp_path / "iso_roads.csv").stat().st_size > 0
