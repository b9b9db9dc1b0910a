"""The embedded target check: cross-compile a generated step for an ARM Cortex-M7.

The Cortex-M7 with its double-precision FPU (FPv5-D16) is the smallest common MCU that
runs the step in hardware double precision. :func:`cortex_m7_report` compiles the
generated ``.c`` with Debian's ``arm-none-eabi-gcc`` under the strict warning flags and
reports its code size and its memory: the worst-case stack from GCC's own per-function
frame sizes along the call graph (``-fstack-usage -fcallgraph-info=su``), and the
static memory (``.data`` + ``.bss``; the step has none, its state is the caller's).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..exceptions import InputError
from ._build import STRICT_FLAGS
from ._generate import GeneratedC, write_c

__all__ = ["CORTEX_M7_FLAGS", "M7_DEFAULT_OPT", "cortex_m7_report", "find_arm_compiler"]

CORTEX_M7_FLAGS = ("-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb")
"""Target flags: Cortex-M7 with the double-precision FPU, hard-float ABI, Thumb-2."""
M7_DEFAULT_OPT = ("-O2", "-DNLQR_NO_UNROLL")
"""Optimisation of the embedded build."""


def find_arm_compiler() -> str | None:
    """``arm-none-eabi-gcc`` on the PATH, or None."""
    return shutil.which("arm-none-eabi-gcc")


_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*\\n(\d+) bytes \((\w+)\)')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def _worst_stack(callgraph: str, root: str) -> tuple[int, list[str], bool]:
    """Deepest stack from ``root`` over the call graph (GCC's VCG ``.ci`` text).

    Returns ``(bytes, path, bounded)``: ``bounded`` is False when a frame on the graph
    is not static (dynamic allocation). Calls to functions outside the file (libm's
    ``exp``, ``log``, ``sqrt``; ``memset``) have no frame size in the graph and are not
    counted.
    """
    frames: dict[str, int] = {}
    bounded = True
    for title, size, kind in _NODE.findall(callgraph):
        frames[title] = int(size)
        bounded &= kind == "static"
    calls: dict[str, set[str]] = {}
    for src, dst in _EDGE.findall(callgraph):
        calls.setdefault(src, set()).add(dst)
    memo: dict[str, tuple[int, list[str]]] = {}

    def deepest(fn: str, seen: frozenset[str]) -> tuple[int, list[str]]:
        if fn in memo:
            return memo[fn]
        best: tuple[int, list[str]] = (0, [])
        for callee in calls.get(fn, ()):
            if callee in seen:  # recursion: none in the generated code
                raise InputError(f"target: recursion through {callee} in the call graph")
            depth = deepest(callee, seen | {callee})
            if depth[0] > best[0]:
                best = depth
        out = (frames.get(fn, 0) + best[0], [fn.rpartition(":")[2], *best[1]])
        memo[fn] = out
        return out

    total, path = deepest(root, frozenset({root}))
    return total, path, bounded


def cortex_m7_report(
    code: GeneratedC,
    directory: Path,
    *,
    opt: Sequence[str] = M7_DEFAULT_OPT,
    compiler: str | None = None,
) -> dict[str, Any]:
    """Cross-compile ``code`` for a Cortex-M7 and report its sizes (bytes).

    ``opt`` defaults to :data:`M7_DEFAULT_OPT`, ``-O2`` without the forced unrolling of
    the size-specialised kernels (a quarter of the code; the unrolling is for the
    desktop's vector units).

    Returns a dict: ``compiler`` (its version line), ``flags``, ``text`` (code and
    read-only data), ``data`` and ``bss`` (static memory), ``stack`` (the worst-case
    stack of ``nlqr_<name>_step``, libm's frames excluded), ``stack_path`` (that call
    chain), ``stack_bounded`` (no dynamic frames) and ``state_bytes`` (the caller's
    state struct); with a filter also ``observe_stack`` and ``observe_stack_path``, of
    ``nlqr_<name>_observe``.

    Raises
    ------
    nlqr.InputError
        No ``arm-none-eabi-gcc``, or the build failed (with the compiler's message).
    """
    cc = compiler or find_arm_compiler()
    if cc is None:
        raise InputError("target: arm-none-eabi-gcc not found (Debian: gcc-arm-none-eabi)")
    directory = Path(directory)
    _, source = write_c(code, directory)
    obj = directory / f"{code.prefix}.m7.o"
    flags = [*STRICT_FLAGS, *opt, *CORTEX_M7_FLAGS]
    cmd = [cc, *flags, "-fstack-usage", "-fcallgraph-info=su", "-c", str(source), "-o", str(obj)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=directory)
    if proc.returncode != 0:
        raise InputError(f"target: {' '.join(cmd)} failed: {proc.stderr.strip()}")
    size_tool = Path(cc).with_name("arm-none-eabi-size")
    sizes = subprocess.run(
        [str(size_tool) if size_tool.exists() else "arm-none-eabi-size", "-A", str(obj)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    sections = {}
    for line in sizes.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    text = sum(v for k, v in sections.items() if k.startswith((".text", ".rodata")))
    data = sum(v for k, v in sections.items() if k.startswith(".data"))
    bss = sum(v for k, v in sections.items() if k.startswith(".bss"))
    graph = obj.with_suffix(".ci").read_text()
    root = f"{code.prefix}_step"  # a public function: its title has no file prefix
    stack, path, bounded = _worst_stack(graph, root)
    version = subprocess.run([cc, "--version"], capture_output=True, text=True, check=True)
    report = {
        "compiler": version.stdout.splitlines()[0],
        "flags": " ".join([*opt, *CORTEX_M7_FLAGS]),
        "text": text,
        "data": data,
        "bss": bss,
        "stack": stack,
        "stack_path": path,
        "stack_bounded": bounded,
        "state_bytes": code.state_bytes,
    }
    if code.n_sensors:
        stack, path, bounded = _worst_stack(graph, f"{code.prefix}_observe")
        report.update(observe_stack=stack, observe_stack_path=path)
        report["stack_bounded"] = report["stack_bounded"] and bounded
    return report
