"""Compile a generated C step with the system compiler and call it from Python (ctypes).

This is the verification path (tests, benchmarks, a user checking the generated code
against the library): the step itself needs neither Python nor this module.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import Observer
from ..exceptions import InputError
from ..integrate import RK4_WORK_ROWS, rk4_stepper
from ..model import KernelPlant
from ._generate import GeneratedC, write_c

__all__ = ["STRICT_FLAGS", "CStep", "compile_shared", "find_compiler", "rk4_readings"]

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror")
"""The warning flags the generated code is held to."""


def find_compiler() -> str | None:
    """The C compiler: ``$CC`` if set, else ``cc`` or ``gcc`` on the PATH; None if none."""
    env = os.environ.get("CC")
    if env:
        return shutil.which(env) or None
    return shutil.which("cc") or shutil.which("gcc")


def compile_shared(
    code: GeneratedC,
    directory: Path,
    *,
    opt: Sequence[str] = ("-O2",),
    compiler: str | None = None,
) -> Path:
    """Write ``code`` into ``directory`` and build ``lib<prefix>.so`` from it.

    Compiled with :data:`STRICT_FLAGS` (so any warning fails the build), ``opt`` and
    ``-fPIC -shared``; linked with libm.

    Raises
    ------
    nlqr.InputError
        No C compiler, or the build failed (the compiler's message is included).
    """
    cc = compiler or find_compiler()
    if cc is None:
        raise InputError("compiler: no C compiler found (set CC, or install gcc)")
    _, source = write_c(code, directory)
    lib = Path(directory) / f"lib{code.prefix}.so"
    cmd = [cc, *STRICT_FLAGS, *opt, "-fPIC", "-shared", str(source), "-o", str(lib), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise InputError(f"compiler: {' '.join(cmd)} failed: {proc.stderr.strip()}")
    return lib


class _Diag(ctypes.Structure):
    _fields_ = [
        ("residual", ctypes.c_double),
        ("status", ctypes.c_int),
        ("detail", ctypes.c_int),
        ("iterations", ctypes.c_int),
        ("warm", ctypes.c_int),
        ("fallback", ctypes.c_int),
    ]


class CStep:
    """A compiled C step loaded with ctypes: ``u, diag = step(x)``.

    Parameters
    ----------
    code : GeneratedC
        The generated code (for its sizes and the state's layout).
    library : Path
        The shared library built from it (:func:`compile_shared`).
    warm : bool
        Warm start (the default of ``nlqr_<name>_init``); False solves every sample
        cold by the sign method.
    """

    def __init__(self, code: GeneratedC, library: Path, *, warm: bool = True) -> None:
        self._code = code
        self._lib = ctypes.CDLL(str(library))
        pre = code.prefix
        self._init = getattr(self._lib, f"{pre}_init")
        self._reset = getattr(self._lib, f"{pre}_reset")
        self._step = getattr(self._lib, f"{pre}_step")
        size_fn = getattr(self._lib, f"{pre}_state_size")
        size_fn.restype = ctypes.c_ulong
        if size_fn() != code.state_bytes:
            raise InputError(f"library: state size {size_fn()} bytes, expected {code.state_bytes}")
        self._state = (ctypes.c_char * code.state_bytes)()
        self._init(self._state)
        ctypes.c_int.from_buffer(self._state, code.offsets["warm"]).value = int(bool(warm))
        self._x = np.zeros(code.n_states)
        self._u = np.zeros(code.n_inputs)
        self._diag = _Diag()
        dptr = ctypes.POINTER(ctypes.c_double)
        self._step.argtypes = [ctypes.c_void_p, dptr, dptr, ctypes.POINTER(_Diag)]
        self._step.restype = ctypes.c_int
        self._xp = self._x.ctypes.data_as(dptr)
        self._up = self._u.ctypes.data_as(dptr)
        self._sp = ctypes.addressof(self._state)
        if code.n_sensors:
            self._observe = getattr(self._lib, f"{pre}_observe")
            self._observe.argtypes = [ctypes.c_void_p, dptr, dptr, ctypes.POINTER(_Diag)]
            self._observe.restype = ctypes.c_int
            self._uo = np.zeros(code.n_inputs)
            self._y = np.zeros((code.reading_rows, code.n_sensors))
            self._uop = self._uo.ctypes.data_as(dptr)
            self._yp = self._y.ctypes.data_as(dptr)

    def reset(self) -> None:
        """Forget the warm start's history and the held gain."""
        self._reset(self._state)

    def params(self, which: str = "pp") -> np.ndarray:
        """A view of the plant (``"pp"``) or cost (``"cp"``) parameters in the state."""
        count = len(self._code.plant_params if which == "pp" else self._code.cost_params)
        return self._doubles(which, count)

    def _doubles(self, field: str, count: int) -> np.ndarray:
        return np.frombuffer(
            memoryview(self._state).cast("B"),
            dtype=np.float64,
            count=count,
            offset=self._code.offsets[field],
        )

    @property
    def xhat(self) -> np.ndarray:
        """A view of the filter's estimate x^ (n,) in the state (with an observer)."""
        return self._doubles("xhat", self._code.n_states)

    @property
    def gain(self) -> np.ndarray:
        """A view of the filter's gain L (n, p) in the state (with an observer)."""
        code = self._code
        return self._doubles("gain", code.n_states * code.n_sensors).reshape(
            code.n_states, code.n_sensors
        )

    def observe(self, u: Any, y: Any) -> dict[str, float]:
        """The filter over one sample (``nlqr_<name>_observe``): the applied control
        ``u`` (m,) and the readings ``y`` (``reading_rows``, p): at the RK4 stages
        (4 substeps rows), or the sample instant's alone (1 row, an observer with
        ``readings="held"``); returns the diagnostics of the sample's dual CARE."""
        if not self._code.n_sensors:
            raise InputError("observe: this code was generated without an observer")
        self._uo[:] = np.asarray(u, dtype=np.float64)
        self._y[:, :] = np.asarray(y, dtype=np.float64)
        status = self._observe(self._sp, self._uop, self._yp, ctypes.byref(self._diag))
        return self._diagnostics(status)

    def _diagnostics(self, status: int) -> dict[str, float]:
        d = self._diag
        return {
            "status": status,
            "detail": d.detail,
            "iterations": d.iterations,
            "residual": d.residual,
            "warm": bool(d.warm),
            "fallback": bool(d.fallback),
        }

    def __call__(self, x: Any) -> tuple[np.ndarray, dict[str, float]]:
        """One step at state ``x`` (n,): the control u (m,) and the diagnostics."""
        self._x[:] = np.asarray(x, dtype=np.float64)
        status = self._step(self._sp, self._xp, self._up, ctypes.byref(self._diag))
        return self._u.copy(), self._diagnostics(status)


def rk4_readings(
    plant: KernelPlant,
    observer: Observer,
    x: np.ndarray,
    u: np.ndarray,
    t: float,
    h: float,
    w: np.ndarray,
    noise: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """One RK4 step of the plant as the compiled loop takes it, and what the observer's
    sensors read at its stages: the input of ``nlqr_<name>_observe``.

    Parameters
    ----------
    plant : KernelPlant
    observer : Observer
        Its sensor rows ``ma`` and ``mx``.
    x : ndarray (n,)
        The state at ``t`` (s).
    u : ndarray (m,)
        The held input.
    h : float
        The step, s.
    w : ndarray (3, q)
        The disturbance at t, t + h/2 and t + h.
    noise : ndarray (p,)
        The sensors' noise and bias over the step.

    Returns
    -------
    x_next : ndarray (n,)
    y : ndarray (4, p)
        y = M_a x' + M_x x + noise at the four stages (t, x), (t + h/2, x + h k1 / 2),
        (t + h/2, x + h k2 / 2), (t + h, x + h k3).
    """
    rhs, pp = plant.functions.rhs, plant.param_values
    y = np.zeros((4, observer.p))

    def stage(ctx: None, stage: int, t: float, xs: np.ndarray, out: np.ndarray) -> float:
        rhs(t, xs, u, w[(stage + 1) // 2], pp, out)
        y[stage] = observer.ma @ out + observer.mx @ xs + noise
        return 0.0

    x_next = np.array(x, dtype=np.float64)
    rk4_stepper(stage)(None, t, h, x_next, np.zeros((RK4_WORK_ROWS, x.size)))
    return x_next, y
