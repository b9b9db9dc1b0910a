"""The generated C filter (``nlqr_<name>_observe``) against the library's observer.

The realistic suspension of ``nlqr codegen suspension`` (SDW with road holding, the
limited actuator) in its output-feedback run on the 5.5 cm bump: the controller sees
the filter's estimate, the filter reads a body and a wheel accelerometer and a
deflection sensor, with their noise and bias. The plant is integrated here (the RK4 and
zero-order hold of :func:`nlqr.simulate` (compiled engine)); the C step computes u from the C
filter's estimate, and the C filter reads the sensors at the plant's RK4 stages, with the
noise the library's run draws. Every sample's control and estimate must agree with
the compiled ``simulate``'s to 1e-9, with the SDRE filter (warm and cold) and the fixed one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nlqr import SDREController, simulate
from nlqr.codegen import CStep, compile_shared, find_compiler, generate_c, rk4_readings
from nlqr.exceptions import InputError
from nlqr.experiments.suspension import output_feedback_design
from nlqr.roads import Bump
from nlqr.simulation import observer_records
from nlqr.simulation._simulate import _grid

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc)")

RATE, SUBSTEPS, T_FINAL = 1000.0, 10, 1.0


def _design(gain="sdre", seed=3, readings="stages"):
    feedback = "observer" if gain == "sdre" else "observer-fixed"
    design = output_feedback_design(feedback=feedback, seed=seed)
    assert (design.control_rate, design.substeps) == (RATE, SUBSTEPS)
    road = design.car.road_input(Bump(a=0.055))
    return design.car, design.cost, road, dataclasses.replace(design.observer, readings=readings)


def _library(car, cost, road, observer, warm):
    return simulate(
        car,
        SDREController(car, cost, observer=observer, warm_start=warm),
        road,
        t_final=T_FINAL,
        control_rate=RATE,
        substeps=SUBSTEPS,
        on_fallback="ignore",
        engine="compiled",
    )


def _c_loop(car, road, observer, step):
    """The output-feedback loop with the C step and the C filter."""
    kp = car.kernel_plant()
    x, samples, _, h, wh = _grid(kp, road, T_FINAL, RATE, SUBSTEPS, None)
    noise = observer_records(observer, kp, samples, RATE, SUBSTEPS)[0].noise
    us, xhats, diags, obs_diags = [], [step.xhat.copy()], [], []
    for s in range(samples):
        u, diag = step(step.xhat)
        us.append(u)
        diags.append(diag)
        y = np.zeros((4 * SUBSTEPS, observer.p))
        for jj in range(SUBSTEPS):
            j = s * SUBSTEPS + jj
            x, y[4 * jj : 4 * jj + 4] = rk4_readings(
                kp, observer, x, u, j * h, h, wh[2 * j : 2 * j + 3], noise[s]
            )
        held = observer.readings == "held"  # the sample instant's reading alone
        obs_diags.append(step.observe(u, y[:1] if held else y))
        xhats.append(step.xhat.copy())
    return np.array(us), np.array(xhats), diags, obs_diags


@pytest.mark.parametrize(
    ("gain", "warm", "readings"),
    [("sdre", True, "stages"), ("sdre", False, "stages"), ("fixed", True, "stages"),
     ("sdre", True, "held"), ("fixed", True, "held")],
    ids=["sdre-warm", "sdre-cold", "fixed", "sdre-held", "fixed-held"],
)  # fmt: skip
def test_output_feedback_agrees_with_compiled_simulate(tmp_path, gain, warm, readings):
    car, cost, road, observer = _design(gain, readings=readings)
    code = generate_c(cost, name="susp", observer=observer, control_rate=RATE,
                      substeps=SUBSTEPS)  # fmt: skip
    assert code.reading_rows == (1 if readings == "held" else 4 * SUBSTEPS)
    step = CStep(code, compile_shared(code, tmp_path), warm=warm)
    res = _library(car, cost, road, observer, warm)
    u_c, xhat_c, diags, obs_diags = _c_loop(car, road, observer, step)
    u_lib = res.u[::SUBSTEPS][: u_c.shape[0]]
    xhat_lib = res.diagnostics["xhat"][::SUBSTEPS]
    scale_u = max(1.0, np.max(np.abs(u_lib)))
    assert np.max(np.abs(u_c - u_lib)) <= 1e-9 * scale_u
    for i in range(car.n_states):  # each state against its own scale
        scale = max(1e-6, np.max(np.abs(xhat_lib[:, i])))
        assert np.max(np.abs(xhat_c[:, i] - xhat_lib[:, i])) <= 1e-9 * scale
    fallback = np.array([d["fallback"] for d in diags])  # the control's held gain
    np.testing.assert_array_equal(fallback, res.diagnostics["fallback"])
    fallback = np.array([d["fallback"] for d in obs_diags])  # the filter's
    np.testing.assert_array_equal(fallback, res.diagnostics["observer_fallback"])
    if gain == "sdre":
        warm_c = np.array([d["warm"] for d in obs_diags])
        assert warm_c.any() == warm  # the chord steps are exercised, or not at all
        assert not fallback.any()


def test_observe_needs_an_observer(tmp_path):
    car, cost, _, observer = _design()
    code = generate_c(cost, name="plain")
    step = CStep(code, compile_shared(code, tmp_path))
    with pytest.raises(InputError, match="observe"):
        step.observe(np.zeros(1), np.zeros((4, 3)))
    with pytest.raises(InputError, match="control_rate"):
        generate_c(cost, name="susp", observer=observer)
    with pytest.raises(InputError, match="substeps"):
        generate_c(cost, name="susp", observer=observer, control_rate=RATE, substeps=0)
    with pytest.raises(InputError, match="RK4"):  # the filter is too fast for one substep
        generate_c(cost, name="susp", observer=observer, control_rate=RATE, substeps=1)
