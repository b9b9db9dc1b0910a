"""A model's kernels behind C entry points, and the calls by address the compiled loop makes.

The compiled loop (:mod:`nlqr.simulation._loop`) is one function, compiled once per
machine and cached by numba with the rest of nlqr. It reaches a model's kernels through
their addresses, passed at run time as a :class:`KernelAddresses` record, instead of
being specialised to each model: a loop specialised to one model holds the whole Riccati
machinery in its own machine code, so every new model cost a compile of it (about two
minutes here), in every process where its kernels could not be imported.

Each kernel gets a ``numba.cfunc`` wrapper of a fixed C signature, every argument a
``double *`` (and ``t`` a double), with the array shapes of the model baked in:

* ``void sdc(x, p, A, B)``, ``void dist(x, p, E)``,
  ``void rhs(t, x, u, w, p, out)``,
* ``int64 weights(x, p, c, A, B, Q, N, R)``, ``double running(x, u, p, c)``.

Where every kernel is importable (every generated model, and hand-written kernels defined
at the top level of a module), the wrappers are written as a module of their own into
the cache directory and cached on disk, so a fresh process loads them; otherwise they are
compiled in the process (a second or so each).

The loop calls them with :func:`call_sdc`, :func:`call_dist`, :func:`call_rhs`,
:func:`call_weights` and :func:`call_running`, which pass the data pointers of
C-contiguous float64 arrays. The array shapes are the caller's responsibility: the
wrappers read and write exactly the model's declared shapes.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba as nb
from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic

from ._codegen import load_module, module_hash
from ._kernels import KernelCost, KernelPlant, module_of

__all__ = [
    "KernelAddresses",
    "addresses_for",
    "call_dist",
    "call_rhs",
    "call_running",
    "call_sdc",
    "call_weights",
]


class KernelAddresses(NamedTuple):
    """The addresses of a model's C entry points (see the module docstring)."""

    sdc: int
    dist: int
    rhs: int
    weights: int
    running: int


def _pointer_call(ret: types.Type) -> Any:
    """An intrinsic ``call(address, args)`` calling the C function at ``address`` with
    the data pointer of each array in the tuple ``args`` (float64, C order) and each
    float as a double; it returns ``ret``."""

    @intrinsic
    def call(typingctx, address, args):  # type: ignore[no-untyped-def]
        if not isinstance(address, types.Integer) or not isinstance(args, types.BaseTuple):
            return None
        for ty in args:
            array = isinstance(ty, types.Array) and ty.dtype == types.float64
            if not ((array and ty.layout == "C") or ty == types.float64):
                raise nb.core.errors.TypingError(
                    f"kernel call: expected C-contiguous float64 arrays or floats, found {ty}"
                )

        def codegen(context, builder, sig, llargs):  # type: ignore[no-untyped-def]
            addr, tup = llargs
            values = []
            for i, ty in enumerate(sig.args[1]):
                v = builder.extract_value(tup, i)
                if isinstance(ty, types.Array):
                    v = context.make_array(ty)(context, builder, v).data
                values.append(v)
            rty = ir.VoidType() if ret == types.void else context.get_value_type(ret)
            fnty = ir.FunctionType(rty, [v.type for v in values])
            result = builder.call(builder.inttoptr(addr, fnty.as_pointer()), values)
            return context.get_dummy_value() if ret == types.void else result

        return ret(address, args), codegen

    return call


_call_void = _pointer_call(types.void)
_call_int = _pointer_call(types.int64)
_call_float = _pointer_call(types.float64)


@nb.njit(cache=True, nogil=True, inline="always")
def call_sdc(k, x, p, a, b):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A(x) into ``a`` and B(x) into ``b`` by the model at ``k`` (:class:`KernelAddresses`)."""
    _call_void(k.sdc, (x, p, a, b))


@nb.njit(cache=True, nogil=True, inline="always")
def call_dist(k, x, p, e):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """E(x) into ``e``."""
    _call_void(k.dist, (x, p, e))


@nb.njit(cache=True, nogil=True, inline="always")
def call_rhs(k, t, x, u, w, p, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The true x' = f(t, x, u, w) into ``out``."""
    _call_void(k.rhs, (t, x, u, w, p, out))


@nb.njit(cache=True, nogil=True, inline="always")
def call_weights(k, x, p, c, a, b, q, nm, r):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Q(x), N(x), R(x); returns the weights kernel's code (0, or 1 + a bad output)."""
    return _call_int(k.weights, (x, p, c, a, b, q, nm, r))


@nb.njit(cache=True, nogil=True, inline="always")
def call_running(k, x, u, p, c):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The running cost L(x, u)."""
    return _call_float(k.running, (x, u, p, c))


# -- the wrappers -------------------------------------------------------------------------

_P = "_t.CPointer(_t.float64)"
_WRAPPERS = (
    # name, C signature, arguments with their shapes (None: a double)
    ("sdc", f"_t.void({_P}, {_P}, {_P}, {_P})", (("x", "n"), ("p", "np"), ("a", "n, n"),
                                                 ("b", "n, m"))),
    ("dist", f"_t.void({_P}, {_P}, {_P})", (("x", "n"), ("p", "np"), ("e", "n, q"))),
    ("rhs", f"_t.void(_t.float64, {_P}, {_P}, {_P}, {_P}, {_P})",
     (("t", None), ("x", "n"), ("u", "m"), ("w", "q"), ("p", "np"), ("out", "n"))),
    ("weights", f"_t.int64({_P}, {_P}, {_P}, {_P}, {_P}, {_P}, {_P}, {_P})",
     (("x", "n"), ("p", "np"), ("c", "nc"), ("a", "n, n"), ("b", "n, m"), ("q", "n, n"),
      ("nm", "n, m"), ("r", "m, m"))),
    ("running", f"_t.float64({_P}, {_P}, {_P}, {_P})",
     (("x", "n"), ("u", "m"), ("p", "np"), ("c", "nc"))),
)  # fmt: skip


def _wrapper_source(dims: dict[str, int], *, cache: bool) -> list[str]:
    """The cfunc wrappers of the five kernels, which are bound as ``_sdc`` ... ``_running``."""
    lines = []
    for name, sig, args in _WRAPPERS:
        params = ", ".join(a for a, _ in args)
        views = []
        for a, shape in args:
            if shape is None:
                views.append(a)
            else:
                size = ", ".join(str(dims[s.strip()]) for s in shape.split(","))
                views.append(f"nb.carray({a}, ({size},))")
        ret = "" if name in ("sdc", "dist", "rhs") else "return "
        lines += [
            "",
            f"@nb.cfunc({sig}, cache={cache})",
            f"def {name}({params}):  # pragma: no cover - compiled",
            f"    {ret}_{name}({', '.join(views)})",
        ]
    return lines


def _import_lines(stem: str | None, named: tuple[tuple[str, Any], ...]) -> list[str] | None:
    """Lines binding each alias of ``named`` (alias, function): from the generated module
    ``stem``, or from the function's own module; None when one is not importable."""
    if stem is not None:
        return [f"_m = import_generated({stem!r})"] + [
            f"{alias} = _m.{alias[1:]}" for alias, _ in named
        ]
    lines = []
    for alias, fn in named:
        mod = module_of(fn)
        if mod is None:
            return None
        lines.append(f"from {mod} import {fn.__name__} as {alias}")
    return lines


def _kernel_imports(plant: KernelPlant, cost: KernelCost) -> list[str] | None:
    """Import lines that bind ``_sdc``, ``_dist``, ``_rhs``, ``_weights`` and ``_running``,
    or None when a kernel is not importable."""
    fp, fc = plant.functions, cost.functions
    own = _import_lines(
        plant.kernels.stem, (("_sdc", fp.sdc), ("_dist", fp.dist), ("_rhs", fp.rhs))
    )
    cost_lines = _import_lines(
        cost.kernels.stem, (("_weights", fc.weights), ("_running", fc.running))
    )
    if own is None or cost_lines is None:
        return None
    return ["from nlqr.model._codegen import import_generated", *own, *cost_lines]


_ADDRESSES: dict[tuple[Any, ...], tuple[KernelAddresses, tuple[Any, ...]]] = {}


def addresses_for(plant: KernelPlant, cost: KernelCost) -> KernelAddresses:
    """The C entry points of a model's kernels (compiled, or loaded from the cache, once
    per process)."""
    dims = {
        "n": plant.n_states, "m": plant.n_inputs, "q": plant.n_disturbances,
        "np": len(plant.param_names), "nc": len(cost.param_names),
    }  # fmt: skip
    key = (plant.kernels, cost.kernels, *dims.values())
    if key in _ADDRESSES:
        return _ADDRESSES[key][0]
    imports = _kernel_imports(plant, cost)
    header = ['"""C entry points of one model\'s kernels (generated by nlqr; do not edit)."""',
              "import numba as nb", "from numba import types as _t"]  # fmt: skip
    if imports is not None:
        source = "\n".join([*header, *imports, *_wrapper_source(dims, cache=True), ""])
        mod = load_module(f"abi_{module_hash(source)}", source)
        cfuncs = tuple(getattr(mod, name) for name, _, _ in _WRAPPERS)
    else:
        fp, fc = plant.functions, cost.functions
        scope: dict[str, Any] = {
            "_sdc": fp.sdc, "_dist": fp.dist, "_rhs": fp.rhs,
            "_weights": fc.weights, "_running": fc.running, "nb": nb,
        }  # fmt: skip
        exec("\n".join([*header[1:], *_wrapper_source(dims, cache=False)]), scope)  # noqa: S102
        cfuncs = tuple(scope[name] for name, _, _ in _WRAPPERS)
    addresses = KernelAddresses(*(int(c.address) for c in cfuncs))
    _ADDRESSES[key] = (addresses, cfuncs)  # the cfuncs keep their code alive
    return addresses
