"""The sensors of the realistic suspension and the design of its Kalman-Bucy filter.

Three sensors, as production semi-active and active suspensions carry them: a body
accelerometer (y1''), a wheel accelerometer (y2'') and a suspension-deflection sensor
(y1 - y2). Their defaults (declared in :data:`~nlqr.experiments.suspension.SUSPENSION`):

* **Accelerometers.** Analog Devices ADXL103/ADXL203 (automotive-qualified MEMS, used
  for vehicle dynamics and chassis control): typical noise floor 110 ug/sqrt(Hz)
  (data sheet, Rev. E) for the +/-1.7 g part on the body. The wheel needs the +/-18 g
  part (the wheel accelerates at up to a few g on the 11 cm bump); its density is taken
  ten times the body sensor's, 1.1 mg/sqrt(Hz), an assumption (the data sheet quotes
  the floor of the 1.7 g part). Bias: the residual after a standstill calibration (the
  car at rest reads gravity only), the 0 g offset drift over a 40 K temperature
  swing, about 0.1 mg/K: 4 mg on the body, an assumption of 20 mg on the wheel.
* **Deflection sensor.** A potentiometric stroke sensor read by a 12-bit converter over
  +/-0.1 m: a quantization step q = 49 um, white quantization noise of standard
  deviation q / sqrt(12) = 14 um at the 1 kHz control rate, i.e. a density of
  14 um * sqrt(2 / 1 kHz) = 0.63 um/sqrt(Hz); bias 0.5 mm (ride-height calibration),
  an assumption.

A data-sheet density is one-sided (RMS noise = density * sqrt(bandwidth)); the loop's
``Observer.noise_density`` is the two-sided one (variance density^2 * rate per sample),
so it is the data-sheet value divided by sqrt(2), and so is the filter's V = density^2.

**The filter's W** is the intensity of what its model does not know:

* The road. ISO 8608 gives the road's displacement PSD Gd(n) = Gd(n0) (n / n0)^-2
  (n0 = 0.1 cycle/m; w = 2). At speed v the road rate d' is then white, with one-sided
  PSD (2 pi)^2 Gd(n0) n0^2 v, so the intensity of the road state's noise is
  W_zr = 2 pi^2 Gd(n0) n0^2 v (two-sided): 1.0e-3 m^2/s for class C at 20 m/s. The
  filter is designed for the class and speed of the run (the car knows its speed from
  the wheel speeds; the class is what a road classifier would give, an optimistic
  assumption). On a bump the design is class C at 20 m/s.
* Model error on the body and the wheel: the design model is the true plant except
  where the tyre lifts off and for the parameters' spread. A 5 % error of the strut
  force on class C (about 13 N, 0.046 m/s^2 on the body, correlated over about 0.1 s)
  gives W_v1 = 2 sigma^2 tau_c = 4e-4 m^2/s^3; the tyre force adds 10 N on the wheel
  (0.34 m/s^2 over about 0.02 s, the wheel hop): W_v2 = 5e-3 m^2/s^3. The actuator's
  force tracks its command to about 50 N over tau: W_fa = 2 * 50^2 * tau = 170 N^2/s.
  The positions have no noise of their own (W = 0).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ...plants import QuarterCar
from ...roads import ISO8608_GD_N0, ISO8608_N0
from ...simulation import Observer

__all__ = ["relative_coordinates", "road_intensity", "sensor_rows", "suspension_observer"]

MICRO_G = 9.81e-6
"""1 ug in m/s^2."""


def road_intensity(road_class: str, speed: float) -> float:
    """W_zr = 2 pi^2 Gd(n0) n0^2 v, m^2/s: the two-sided intensity of the road rate.

    ``Gd(n0)`` is the class's geometric-mean displacement PSD at n0 = 0.1 cycle/m
    (:data:`~nlqr.roads.ISO8608_GD_N0`, as :class:`~nlqr.roads.ISO8608Road` uses it),
    ``speed`` in m/s.
    """
    return float(2.0 * np.pi**2 * ISO8608_GD_N0[road_class] * ISO8608_N0**2 * speed)


def sensor_rows(car: QuarterCar) -> tuple[np.ndarray, np.ndarray]:
    """M_a and M_x (3, n): body accelerometer y1'', wheel accelerometer y2'',
    deflection y1 - y2."""
    n = car.n_states
    ma = np.zeros((3, n))
    mx = np.zeros((3, n))
    ma[0, 1] = 1.0
    ma[1, 3] = 1.0
    mx[2, 0] = 1.0
    mx[2, 2] = -1.0
    return ma, mx


def relative_coordinates(car: QuarterCar) -> np.ndarray:
    """T (n, n) with x = T z, z = (y1 - y2, y1', y2 - zr, y2', zr[, fa]) for the
    realistic car and z = (y1 - y2, y1', y2, y2') for the seed's.

    The coordinates the filter's dual CARE is solved in (:class:`~nlqr.Observer`,
    ``coordinates``): the deflections the sensors see are separate from the absolute
    level, which relative sensors and accelerometers pin down only slowly.
    """
    n = car.n_states
    t = np.eye(n)
    t[0, 2] = 1.0  # y1 = (y1 - y2) + y2
    if car.realistic:
        t[0, 4] = 1.0  # ... + zr
        t[2, 4] = 1.0  # y2 = (y2 - zr) + zr
    return t


def suspension_observer(
    car: QuarterCar, case: Mapping[str, Any], *, gain: str, seed: int
) -> Observer:
    """The study's :class:`~nlqr.Observer` of ``car`` for a case of
    :data:`~nlqr.experiments.suspension.SUSPENSION` (sensor and W parameters by name).

    ``gain`` is ``"sdre"`` or ``"fixed"``; ``seed`` seeds the sensor noise.
    """
    one_sided = np.array([
        float(case["acc_body_density"]) * MICRO_G,
        float(case["acc_wheel_density"]) * MICRO_G,
        float(case["defl_density"]),
    ])  # fmt: skip
    density = one_sided / np.sqrt(2.0)
    bias = np.array([float(case["acc_body_bias"]), float(case["acc_wheel_bias"]),
                     float(case["defl_bias"])])  # fmt: skip
    cls = case["road_class"] if case["road"] == "iso" else "C"
    speed = float(case["speed"]) if case["road"] == "iso" else 20.0
    if case.get("filter_road_class", "run") != "run":
        cls = str(case["filter_road_class"])
    w = np.zeros(car.n_states)
    w[1] = float(case["w_body"])
    w[3] = float(case["w_wheel"])
    if car.realistic:
        w[4] = road_intensity(cls, speed)
    if car.actuator_tau > 0:
        w[5] = float(case["w_force"])
    ma, mx = sensor_rows(car)
    noisy = float(case["sensors"] == "realistic")
    limit = np.inf if car.f_max is None else float(car.f_max)
    return Observer(
        ma=ma, mx=mx, w=np.diag(w), v=np.diag(density**2),
        noise_density=density * noisy, bias=bias * noisy, gain=gain,  # type: ignore[arg-type]
        seed=seed, coordinates=relative_coordinates(car),
        u_min=[-limit], u_max=[limit],
    )  # fmt: skip
