"""The direction of imports is the architecture: an AST check of src/nlqr.

Fails on
* an import cycle between modules of nlqr at module level (function-level imports
  are checked too: a cycle there is one worked around, not removed; an import under
  ``if TYPE_CHECKING:`` never runs and is in no cycle);
* an upward import: a module importing one of a higher layer (:data:`LAYERS`);
* a private name imported across packages: a name with a leading underscore, or any
  name from a module with one (``nlqr.riccati._sign``), imported by a module of another
  package (a sub-package importing from a sibling package's private module counts), or
  a private attribute read from an imported nlqr module;
* a function with more than 8 positional parameters, outside the compiled kernels
  listed in :data:`KERNELS_WITH_MANY_PARAMETERS`.

A package's ``__init__`` may import its own modules and sub-packages, and the top-level
``nlqr/__init__.py`` may import anything. For the direction and the privacy of imports,
names under ``if TYPE_CHECKING:`` are imports too: the type checker follows them.
"""

from __future__ import annotations

import ast
import functools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "nlqr"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("nlqr.version", "nlqr.exceptions", "nlqr._numba_cache"),
    ("nlqr.riccati",),
    ("nlqr.model",),
    ("nlqr.integrate",),
    ("nlqr.roads", "nlqr.metrics"),
    ("nlqr.controllers",),
    ("nlqr.simulation",),
    ("nlqr.plants",),
    ("nlqr.interop",),
    ("nlqr.studies",),
    ("nlqr.experiments.runner",),
    (
        "nlqr.experiments.sweep",
        "nlqr.experiments.paper",
        "nlqr.experiments.suspension",
        "nlqr.experiments.audit",
    ),
    ("nlqr.experiments.tune",),
    ("nlqr.experiments", "nlqr.experiments._bench"),
    ("nlqr.codegen",),
    ("nlqr.plotting",),
    ("nlqr.cli",),
    ("nlqr",),
)
"""Layers, lowest first: a module may import from its own layer and the ones below.
The most specific prefix names a module's layer (``nlqr.experiments.sweep._store`` is in
``nlqr.experiments.sweep``'s, ``nlqr.experiments._bench`` in the top experiments one).
Core, then models, then what runs them (controllers, the closed loop), then the
quarter car and the studies built on all of it, then the generated C, the plots (which
read the studies' results), the command line and, above all, the package root (which
imports everything: nothing imports it back)."""

KERNELS_WITH_MANY_PARAMETERS: dict[str, str] = {
    # numba.njit functions cannot declare keyword-only parameters, so a kernel that
    # takes more than 8 arguments takes them positionally. The ones below are called
    # per sample from compiled code with a caller's workspace; the reason says why each
    # still takes loose arguments.
    "nlqr.riccati._sign.lyapunov_sign": "the Lyapunov solve's matrices, scratch and "
    "(tol, max_iter); called with views of the workspace's stacked arrays",
    "nlqr.riccati._sign.prepare": "the CARE problem (a, b, q, r, nm, has_n) and the "
    "arrays it fills, which are fields of two different workspaces' callers",
    "nlqr.riccati._sign.care_sign_into": "the CARE problem (a, b, q, r, nm, has_n), "
    "options (tol, max_iter, res_tol) and outputs; TODO: a problem and an options record",
    "nlqr.riccati._sign.care_newton_into": "as care_sign_into",
    "nlqr.riccati._sign.care_chord_into": "as care_sign_into",
    "nlqr.riccati._sign.care_sign_checked": "as care_sign_into",
    "nlqr.riccati._accuracy.posed_residual": "the CARE problem and the candidate P",
    "nlqr.riccati._accuracy._weighted": "the CARE problem and the candidate P",
    "nlqr.riccati._accuracy.forward_error": "the CARE problem and the candidate P",
    "nlqr.riccati._accuracy._posed_newton": "the CARE problem and the candidate P",
    "nlqr.riccati._accuracy.care_sign_report": "as care_sign_into",
    "nlqr.riccati._accuracy.care_sign_solve": "as care_sign_into",
    "nlqr.riccati._accuracy.accuracy_of": "as care_sign_into",
    "nlqr.riccati._batch._batch_kernel": "the batch's stacked problem arrays and the "
    "per-item output arrays, parallelised with prange over the first axis",
    "nlqr.model._abi.call_weights": "an intrinsic-backed call by address: the C "
    "signature of the cost's weights kernel, one pointer an argument",
}


@dataclass(frozen=True)
class Import:
    module: str  # the importing module
    target: str  # the imported module
    name: str | None  # the imported name (None for ``import x``)
    alias: str  # the name it is bound to in the importing module
    toplevel: bool  # executed when the module is imported (not inside a function)
    typing: bool  # under ``if TYPE_CHECKING:``: never executed, so in no cycle


def _module_name(path: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    is_package = parts[-1] == "__init__"
    return ".".join(parts[:-1] if is_package else parts), is_package


MODULES: dict[str, tuple[Path, bool]] = {
    _module_name(p)[0]: (p, _module_name(p)[1]) for p in sorted(SRC.rglob("*.py"))
}
TREES: dict[str, ast.Module] = {
    m: ast.parse(p.read_text(), str(p)) for m, (p, _) in MODULES.items()
}


def _absolute(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


def _walk(node: ast.AST, toplevel: bool, typing: bool) -> Iterator[tuple[ast.AST, bool, bool]]:
    for child in ast.iter_child_nodes(node):
        yield child, toplevel, typing
        inner = toplevel and not isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
        checking = typing or (
            isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test)
        )
        yield from _walk(child, inner, checking)


def _imports() -> list[Import]:
    found: list[Import] = []
    for module, (_, is_package) in MODULES.items():
        for node, toplevel, typing in _walk(TREES[module], True, False):
            if isinstance(node, ast.ImportFrom):
                target = _absolute(module, is_package, node)
                for alias in node.names:
                    bound = alias.asname or alias.name
                    found.append(Import(module, target, alias.name, bound, toplevel, typing))
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    bound = alias.asname or alias.name.partition(".")[0]
                    found.append(Import(module, alias.name, None, bound, toplevel, typing))
    return [i for i in found if i.target == "nlqr" or i.target.startswith("nlqr.")]


IMPORTS = _imports()


def _edge(imp: Import) -> str:
    """The module an import runs: the named submodule, else the module named."""
    sub = f"{imp.target}.{imp.name}"
    return sub if imp.name is not None and sub in MODULES else imp.target


def _package(module: str) -> str:
    """The package that owns a module: its name without the private tail
    (``nlqr.riccati._sign`` -> ``nlqr.riccati``; a package owns itself)."""
    parts = module.split(".")
    if not MODULES.get(module, (None, True))[1]:
        parts = parts[:-1]
    while parts and parts[-1].startswith("_"):
        parts = parts[:-1]
    return ".".join(parts)


def _is_private(module: str) -> bool:
    return any(part.startswith("_") for part in module.split("."))


def _layer(module: str) -> int:
    best, rank = -1, -1
    for i, names in enumerate(LAYERS):
        for prefix in names:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), i
    assert rank >= 0, f"{module} is in no layer: add it to LAYERS"
    return rank


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


@functools.cache
def _cycles(toplevel_only: bool) -> frozenset[str]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for imp in IMPORTS:
        if (imp.toplevel or not toplevel_only) and not imp.typing and _edge(imp) in MODULES:
            graph[imp.module].add(_edge(imp))
    # Tarjan's strongly connected components
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: set[str] = set()

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.add("cycle " + " -> ".join(sorted(comp)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return frozenset(found)


@functools.cache
def _upward() -> frozenset[str]:
    found = set()
    for imp in IMPORTS:
        target = _edge(imp)
        if imp.module == "nlqr" or (
            MODULES[imp.module][1] and _within(target, imp.module)
        ):  # the top level, and a package's __init__ importing its own modules
            continue
        if _layer(target) > _layer(imp.module):
            found.add(f"upward {imp.module} -> {target}")
    return frozenset(found)


@functools.cache
def _private() -> frozenset[str]:
    found = set()
    for imp in IMPORTS:
        target = _edge(imp)
        if imp.module == "nlqr" or _package(imp.module) == _package(target):
            continue
        if MODULES.get(imp.module, (None, False))[1] and _within(target, imp.module):
            continue  # a package's __init__ re-exporting its own (sub-package's) names
        name = imp.name or ""
        if _is_private(target) or (name.startswith("_") and not name.startswith("__")):
            found.add(f"private {imp.module} -> {imp.target}.{name}")
    # a private attribute of what was imported from another package (a module, a
    # namespace such as nlqr.riccati.kernels.sign, or a class): ``sign._prepare``
    for module, tree in TREES.items():
        bound = {
            i.alias
            for i in IMPORTS
            if i.module == module and _package(_edge(i)) != _package(module)
        }
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in bound
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                found.add(f"private {module} -> {node.value.id}.{node.attr}")
    return frozenset(found)


def _jitted(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    return any("jit" in ast.unparse(d) for d in fn.decorator_list)


@functools.cache
def _many_parameters() -> tuple[frozenset[str], frozenset[str]]:
    """(functions over the limit that are not listed, listed kernels that are not)."""
    found, kernels = set(), set()
    for module, tree in TREES.items():
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            params = [*node.args.posonlyargs, *node.args.args]
            if params and params[0].arg in ("self", "cls"):
                params = params[1:]
            if len(params) <= 8:
                continue
            name = f"{module}.{node.name}"
            if name in KERNELS_WITH_MANY_PARAMETERS and _jitted(node):
                kernels.add(name)
            else:
                found.add(f"params {name}")
    return frozenset(found), frozenset(KERNELS_WITH_MANY_PARAMETERS) - kernels


def _report(found: frozenset[str]) -> list[str]:
    return sorted(found)


def test_no_import_cycle_at_module_level():
    assert _report(_cycles(toplevel_only=True)) == []


def test_no_import_cycle_through_function_level_imports():
    assert _report(_cycles(toplevel_only=False)) == []


def test_no_upward_import():
    assert _report(_upward()) == []


def test_no_private_name_imported_across_packages():
    assert _report(_private()) == []


def test_no_function_takes_more_than_8_positional_parameters():
    found, stale = _many_parameters()
    assert _report(found) == []
    assert stale == set(), "listed kernels that are gone or no longer over the limit"


def test_the_checks_see_what_they_check():
    """The scan is not vacuous: it finds nlqr's modules, their imports and layers."""
    assert {"nlqr.riccati._sign", "nlqr.simulation._loop", "nlqr.cli"} <= set(MODULES)
    assert any(i.module == "nlqr.riccati._care" and i.target == "nlqr.riccati._sampled"
               for i in IMPORTS)  # fmt: skip
    assert _layer("nlqr.riccati._sign") < _layer("nlqr.simulation._loop") < _layer("nlqr.cli")
    assert _package("nlqr.riccati._sign") == "nlqr.riccati" == _package("nlqr.riccati")
    assert _layer("nlqr.experiments.sweep._store") == _layer("nlqr.experiments.audit")
