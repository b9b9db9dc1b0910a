"""One run of the realistic-suspension study, and its declaration as a :class:`Runner`.

:func:`run_case` is the one function here that simulates; :data:`SUSPENSION` declares
its parameters (the car, the actuator, the road, the weights, including the road-holding
and the force-aware weight shapes) and its metrics, so a sweep or a tuner can drive it
as the study does.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from ...controllers import (
    RK4_LIMIT,
    ConstraintLayer,
    Controller,
    Observer,
    PassiveController,
    SDREController,
)
from ...exceptions import InputError
from ...metrics import actuator_metrics, iso2631_weighted_rms, peak_abs, rms, travel_metrics
from ...model import KernelCost
from ...plants import RATTLESPACE_LIMIT, QuarterCar, car_bounds, cw_cost, sdw_cost
from ...riccati import solve_care
from ...roads import Bump, ISO8608Road, Road
from ...simulation import SimulationResult, simulate
from ..runner import REQUIRED, FunctionRunner, Metric, Objective, Parameter, ParamValue
from ._sensors import suspension_observer

__all__ = [
    "CONTROLLERS",
    "FEEDBACKS",
    "SUSPENSION",
    "OutputFeedbackDesign",
    "build_case",
    "case_defaults",
    "case_metrics",
    "case_observer",
    "output_feedback_design",
    "run_case",
    "simulate_case",
    "wheel_hop",
]

CONTROLLERS = ("passive", "cw", "sdw", "sdw_rh", "sdw_limit")
"""Passive, the seed's CW and SDW, SDW with the road-holding (and, with the limited
actuator, the force-aware) weights, and SDW with the hard travel bound (and the
actuator's) kept by the constraint layer (:class:`~nlqr.ConstraintLayer`)."""

FEEDBACKS = ("state", "observer", "observer-fixed")
"""Full-state feedback; the SDRE Kalman-Bucy filter (the dual CARE at the estimate at
every sample); the fixed-gain Kalman-Bucy filter of the model at the origin. Both
filters use the sensors of :mod:`._sensors`."""


def _default(name: str) -> float:
    """A weight's default, read from :func:`sdw_cost` or :func:`cw_cost` (written there)."""
    for fn in (sdw_cost, cw_cost):
        param = inspect.signature(fn).parameters.get(name)
        if param is not None:
            return float(param.default)
    raise KeyError(name)


def build_case(case: Mapping[str, Any]) -> tuple[QuarterCar, KernelCost, Road]:
    """The car, the cost and the road of a case (see :data:`SUSPENSION` for the keys)."""
    limited = case["actuator"] == "limited"
    car = QuarterCar(
        c2=float(case["c2"]),
        f_max=float(case["f_max"]) if limited else None,
        actuator_tau=float(case["tau"]) if limited else 0.0,
        unilateral_tyre=True,
    )
    r = float(case["r_limited"] if limited else case["r"])
    name = case["controller"]
    if name in ("passive", "cw"):  # the passive car is scored with the CW cost
        cost = cw_cost(car, q_a=case["q_a"], q_r=case["q_r"], r=r)
    else:
        shape = dict(q_a=case["q_a"], q_r_peak=case["q_r_peak"], theta=case["theta"],
                     delta=case["delta"], r=r)  # fmt: skip
        if name == "sdw_rh":
            shape.update(
                q_t=case["q_t"], q_t_peak=case["q_t_peak"], theta_t=case["theta_t"],
                delta_t=case["delta_t"], r_peak=case["r_peak"] if limited else 0.0,
                theta_f=case["theta_f"], delta_f=case["delta_f"],
            )  # fmt: skip
        bounds = car_bounds(car) if name == "sdw_limit" else None
        cost = sdw_cost(car, **shape, bounds=bounds)
    road: Road
    if case["road"] == "bump":
        road = Bump(a=float(case["a"]))
    else:
        road = ISO8608Road(
            road_class=case["road_class"], speed=float(case["speed"]),
            duration=float(case["duration"]), seed=int(case["seed"]),
        )  # fmt: skip
    return car, cost, road


def case_observer(car: QuarterCar, case: Mapping[str, Any]) -> tuple[Observer | None, int]:
    """The filter of a case and the RK4 substeps its run takes.

    ``case["feedback"]`` (default ``"state"``): no filter, or the sensors of
    :func:`~._sensors.suspension_observer` with the SDRE gain (``"observer"``) or the
    origin's (``"observer-fixed"``), seeded by the road seed. A filter takes more
    substeps than ``case["substeps"]`` where its fastest error mode needs them
    (``h |lambda| <= 2.5``; on class D at 20 m/s, 11 instead of 10).
    """
    feedback = case.get("feedback", "state")
    if feedback not in FEEDBACKS:
        raise InputError(f"feedback: expected one of {', '.join(FEEDBACKS)}, found {feedback!r}")
    substeps = int(case["substeps"])
    if feedback == "state":
        return None, substeps
    gain = "sdre" if feedback == "observer" else "fixed"
    observer = suspension_observer(car, case, gain=gain, seed=int(case["seed"]))
    # the filter's road estimate is fast on rough roads (about 2.7e4 rad/s on class D at
    # 20 m/s): take the RK4 steps its stability needs, no fewer than the case's
    fastest = observer.fastest_mode(car.kernel_plant())
    rate = float(case["control_rate"])
    return observer, max(substeps, math.ceil(fastest / (RK4_LIMIT * rate)))


class OutputFeedbackDesign(NamedTuple):
    """A case's controller and filter (:func:`output_feedback_design`)."""

    car: QuarterCar
    cost: KernelCost  # bound to the car
    observer: Observer
    control_rate: float  # Hz
    substeps: int  # the RK4 steps per sample the filter needs


def output_feedback_design(**changes: ParamValue) -> OutputFeedbackDesign:
    """The controller and the SDRE filter of a case: the declared defaults with
    ``feedback="observer"``, 1 kHz and 10 substeps, updated by ``changes`` (e.g.
    ``feedback="observer-fixed"``, ``seed``); the substeps are those the filter needs
    (:func:`case_observer`). What ``nlqr codegen suspension`` generates C for.
    """
    case: dict[str, Any] = {**case_defaults(), "feedback": "observer", "control_rate": 1000.0,
            "substeps": 10, "duration": 1.0, **changes}  # fmt: skip
    car, cost, _ = build_case(case)
    observer, substeps = case_observer(car, case)
    if observer is None:
        raise InputError("feedback: expected 'observer' or 'observer-fixed', found 'state'")
    return OutputFeedbackDesign(car, cost, observer, float(case["control_rate"]), substeps)


def simulate_case(case: Mapping[str, Any]) -> tuple[QuarterCar, KernelCost, SimulationResult]:
    """Simulate one case; returns the car, the cost, the result.

    ``case["feedback"]`` chooses full-state feedback or a filter (:func:`case_observer`).
    """
    car, cost, road = build_case(case)
    rate = float(case["control_rate"])
    observer, substeps = case_observer(car, case)
    layer = ConstraintLayer() if case["controller"] == "sdw_limit" else None
    controller: Controller = (
        PassiveController(car.n_inputs)
        if case["controller"] == "passive"
        else SDREController(car, cost, observer=observer, constraints=layer)
    )
    res = simulate(
        car, controller, road, t_final=float(case["duration"]), control_rate=rate,
        substeps=substeps, cost=cost, engine="compiled",
        on_fallback="ignore",  # counted in the row
    )  # fmt: skip
    return car, cost, res


def wheel_hop(car: QuarterCar, cost: KernelCost, *, active: bool) -> tuple[float, float]:
    """Damping ratio and frequency (Hz) of the wheel-hop mode at the origin.

    The eigenvalues of A(0) - B K(0) (K from the CARE of the design model at x = 0), or
    of A(0) for the passive car; the wheel hop is the complex pair of largest frequency.
    """
    x0 = np.zeros(car.n_states)
    a, b = car.A(x0), car.B(x0)
    if active:
        q, nm, r = cost.matrices(x0, a, b)
        a = a - b @ solve_care(a, b, q, r, nm).K
    lam = np.linalg.eigvals(a)
    hop = lam[np.argmax(np.abs(lam.imag))]
    return float(-hop.real / abs(hop)), float(abs(hop) / (2.0 * np.pi))


def case_metrics(
    car: QuarterCar, cost: KernelCost, res: SimulationResult, *, active: bool
) -> dict[str, float]:
    """The declared metrics of one run (SI units; see :data:`SUSPENSION`)."""
    o = res.outputs
    acc = o["body_acceleration"]
    travel = travel_metrics(o["rattlespace"], res.dt, RATTLESPACE_LIMIT)
    f_s = car.static_tyre_load
    contact = o["contact_force"]
    dyn = (contact - f_s) / f_s
    force = o["actuator_force"]
    act = actuator_metrics(force, o["strut_velocity"], res.dt)
    command = res.u[:, 0]
    limit = np.inf if car.f_max is None else car.f_max
    zeta, freq = wheel_hop(car, cost, active=active)
    return {
        "wk_rms_accel": iso2631_weighted_rms(acc, 1.0 / res.dt),
        "rms_accel": rms(acc),
        "peak_abs_accel": peak_abs(acc),
        "peak_abs_rattlespace": travel["peak"],
        "rms_travel": travel["rms"],
        "time_beyond_limit": travel["time_beyond_limit"],
        "tyre_off_fraction": float(np.mean(contact <= 0.0)),
        "dynamic_tyre_load": rms(dyn),
        "peak_dynamic_tyre_load": peak_abs(dyn),
        "peak_abs_force": act["peak_force"],
        "rms_force": act["rms_force"],
        "peak_command": peak_abs(command),
        "saturation_fraction": float(np.mean(np.abs(command) > limit)),
        "peak_power": act["peak_power"],
        "mean_abs_power": act["mean_abs_power"],
        "wheel_hop_damping": zeta,
        "wheel_hop_frequency": freq,
        "sdre_fallbacks": float(res.fallbacks),
        "travel_violation": res.bound_violations.get("rattlespace", float("nan")),
        "infeasible_fraction": (
            res.infeasible_samples / res.diagnostics["constraint_blend"].size
            if "constraint_blend" in res.diagnostics
            else float("nan")
        ),
        **_estimation_metrics(res),
    }


def _estimation_metrics(res: SimulationResult) -> dict[str, float]:
    """RMS estimation errors of the body velocity and of the deflection, and the share
    of samples whose dual CARE kept the last gain (NaN with full-state feedback)."""
    xhat = res.diagnostics.get("xhat")
    if xhat is None:
        return dict.fromkeys(("rms_velocity_error", "rms_deflection_error",
                              "observer_fallbacks"), float("nan"))  # fmt: skip
    e = res.x - xhat
    return {
        "rms_velocity_error": rms(e[:, 1]),
        "rms_deflection_error": rms(e[:, 0] - e[:, 2]),
        "observer_fallbacks": float(np.mean(res.diagnostics["observer_fallback"])),
    }


def run_case(case: Mapping[str, Any]) -> dict[str, float]:
    """One run: the case's parameters and settings in, every declared metric out."""
    car, cost, res = simulate_case(case)
    return case_metrics(car, cost, res, active=case["controller"] != "passive")


def _f(
    name: str, default: float, doc: str, unit: str = "", *, gt: float | None = None,
    ge: float | None = None,
) -> Parameter:  # fmt: skip
    return Parameter(name=name, kind="float", default=default, doc=doc, unit=unit, gt=gt, ge=ge)


def _choice(name: str, default: str, choices: tuple[str, ...], doc: str) -> Parameter:
    return Parameter(name=name, kind="str", default=default, choices=choices, doc=doc)


_M = (
    ("wk_rms_accel", "m/s^2", "ISO 2631 Wk-weighted RMS body acceleration (comfort)"),
    ("rms_accel", "m/s^2", "RMS body acceleration"),
    ("peak_abs_accel", "m/s^2", "peak body acceleration"),
    ("peak_abs_rattlespace", "m", "peak suspension travel"),
    ("rms_travel", "m", "RMS suspension travel"),
    ("time_beyond_limit", "s", "time beyond the +/-0.055 m travel limit (limit hits)"),
    ("tyre_off_fraction", "", "fraction of the time the tyre is off the road (lift-off)"),
    ("dynamic_tyre_load", "", "RMS dynamic tyre load / static load"),
    ("peak_dynamic_tyre_load", "", "peak dynamic tyre load / static load"),
    ("peak_abs_force", "N", "peak actuator force applied"),
    ("rms_force", "N", "RMS actuator force applied"),
    ("peak_command", "N", "peak commanded force"),
    ("saturation_fraction", "", "fraction of the time the command exceeds f_max"),
    ("peak_power", "W", "peak actuator power |f v|"),
    ("mean_abs_power", "W", "mean actuator power |f v|"),
    ("wheel_hop_damping", "", "damping ratio of the wheel hop at the origin"),
    ("wheel_hop_frequency", "Hz", "wheel-hop frequency at the origin"),
    ("sdre_fallbacks", "", "SDRE samples that fell back to the last gain"),
    ("travel_violation", "m", "largest travel beyond the bound at any RK4 stage (layer)"),
    ("infeasible_fraction", "", "share of samples the layer could not keep the bound"),
    ("rms_velocity_error", "m/s", "RMS error of the body-velocity estimate (observer runs)"),
    ("rms_deflection_error", "m", "RMS error of the deflection estimate (observer runs)"),
    ("observer_fallbacks", "", "share of samples whose dual CARE kept the last gain"),
)

#: The realistic suspension: one closed-loop run of a controller, an actuator and a road.
SUSPENSION = FunctionRunner(
    name="suspension",
    parameters=(
        _choice(
            "controller",
            "sdw_rh",
            CONTROLLERS,
            "passive, CW, SDW, SDW + road holding, SDW + travel bound",
        ),  # fmt: skip
        _choice(
            "actuator",
            "limited",
            ("ideal", "limited"),
            "ideal force source, or f_max limit and first-order lag",
        ),  # fmt: skip
        _choice("road", "iso", ("bump", "iso"), "the seed's bump, or an ISO 8608 road"),
        _f("a", 0.055, "bump half-height (the seed's eq. (13))", "m", gt=0),
        _choice("road_class", "C", tuple("ABCDEFGH"), "ISO 8608 road class"),
        _f("speed", 20.0, "forward speed on the ISO road", "m/s", gt=0),
        Parameter(name="seed", kind="int", default=0, ge=0, lt=2**63, doc="road seed"),
        _f(
            "f_max",
            3500.0,
            "actuator force limit (a few kN, Lin & Kanellakopoulos 1997)",
            "N",
            gt=0,
        ),  # fmt: skip
        _f("tau", 1.0 / 30.0, "actuator lag (hydraulic spool valve, about 1/30 s)", "s", gt=0),
        _f("c2", QuarterCar().c2, "cubic damper coefficient", "N s^3/m^3", ge=0),
        _f("q_a", _default("q_a"), "body-acceleration weight (seed)", gt=0),
        _f("q_r", _default("q_r"), "CW rattlespace weight (seed)", ge=0),
        _f("q_r_peak", _default("q_r_peak"), "SDW rattlespace quartic multiplier (seed)", gt=0),
        _f("theta", _default("theta"), "SDW rattlespace dead zone (seed)", "m", ge=0),
        _f("delta", _default("delta"), "SDW rattlespace quartic width (seed)", "m", gt=0),
        _f("r", _default("r"), "force weight, ideal actuator (seed)", gt=0),
        _f("r_limited", 1e-2, "command weight with the lag (fa is costed through q_a)", gt=0),
        _f("q_t", 1e5, "road-holding weight on the dynamic tyre load ratio", ge=0),
        _f("q_t_peak", 1e3, "multiplier of its quartic near lift-off", ge=0),
        _f("theta_t", _default("theta_t"), "load ratio where that quartic starts", ge=0),
        _f("delta_t", _default("delta_t"), "load-ratio width in which it reaches 1", gt=0),
        _f("r_peak", 10.0, "force-aware multiplier of R near f_max (limited only)", ge=0),
        _f("theta_f", _default("theta_f"), "|fa| / f_max where R starts to grow", ge=0),
        _f("delta_f", _default("delta_f"), "|fa| / f_max width in which it reaches 1", gt=0),
        _choice("feedback", "state", FEEDBACKS, "full state, SDRE filter or fixed-gain filter"),
        _f(
            "acc_body_density", 110.0, "body accelerometer noise (ADXL103/203)", "ug/sqrt(Hz)", ge=0
        ),
        _f(
            "acc_wheel_density",
            1100.0,
            "wheel accelerometer noise (+/-18 g part, assumed)",
            "ug/sqrt(Hz)",
            ge=0,
        ),
        _f(
            "defl_density",
            6.3e-7,
            "deflection sensor noise (12 bits over +/-0.1 m)",
            "m/sqrt(Hz)",
            ge=0,
        ),
        _f("acc_body_bias", 0.04, "body accelerometer bias (4 mg drift)", "m/s^2"),
        _f("acc_wheel_bias", 0.2, "wheel accelerometer bias (20 mg, assumed)", "m/s^2"),
        _f("defl_bias", 5e-4, "deflection sensor bias (ride-height calibration)", "m"),
        _choice(
            "sensors",
            "realistic",
            ("realistic", "noise-free"),
            "the sensors' noise and bias, or none",
        ),
        _f("w_body", 4e-4, "filter: body-velocity noise (5 % strut-force error)", "m^2/s^3", ge=0),
        _f("w_wheel", 5e-3, "filter: wheel-velocity noise (strut and tyre force)", "m^2/s^3", ge=0),
        _f("w_force", 170.0, "filter: actuator-force noise (50 N tracking)", "N^2/s", ge=0),
        _choice(
            "filter_road_class",
            "run",
            ("run", *"ABCDEFGH"),
            "road class of the filter's W (run: the run's class; C on a bump)",
        ),
    ),
    settings=(
        Parameter(
            name="duration",
            kind="float",
            default=REQUIRED,
            gt=0,
            unit="s",
            doc="simulated time of each run",
        ),  # fmt: skip
        Parameter(
            name="control_rate",
            kind="float",
            default=1000.0,
            gt=0,
            unit="Hz",
            doc="SDRE sample rate",
        ),  # fmt: skip
        Parameter(name="substeps", kind="int", default=10, ge=1, doc="RK4 steps per sample"),
    ),
    metrics=tuple(Metric(name=n, unit=u, doc=d) for n, u, d in _M),
    function=run_case,
    objectives=(
        Objective(name="comfort_road_holding", x="wk_rms_accel", y="dynamic_tyre_load"),
        Objective(name="comfort_travel", x="wk_rms_accel", y="peak_abs_rattlespace"),
    ),
    group="controller",
    facet="road_class",
    sensitivity=("wk_rms_accel", "dynamic_tyre_load", "tyre_off_fraction", "peak_abs_force"),
)


def case_defaults() -> dict[str, ParamValue]:
    """Every parameter's declared default, by name."""
    return {p.name: p.default for p in SUSPENSION.parameters}  # type: ignore[misc]
