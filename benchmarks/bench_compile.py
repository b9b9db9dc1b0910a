"""Where a fresh machine's first compiled simulation spends its compile time.

Scenario: one ``nlqr.simulate`` of the SDW quarter car over the 5.5 cm bump, 2 s at
1 kHz (the first of ``nlqr paper``'s runs), in a process whose numba and nlqr caches
are empty (fresh temporary directories in ``NUMBA_CACHE_DIR`` and ``NLQR_CACHE_DIR``).
Every compile is recorded through numba's ``numba:compile`` event, its start and end,
with the nested compiles subtracted, so that each function's own share is counted once;
the time numba held its LLVM lock is summed from the ``numba:llvm_lock`` event. With
``NUMBA_LLVM_PASS_TIMINGS=1`` in the environment the LLVM pass timings of the loop
itself are printed too.

The figures are wall seconds of one process, so they move with the machine's load: to
compare two versions of the code, run this for each in turn, on the same machine in the
same minutes (or time ``nlqr paper`` from empty caches with ``farm-bench --vs``).

Run:  python benchmarks/bench_compile.py [--top 25] [--json FILE]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import tempfile
import time
from typing import Any


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=25, help="functions to list")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    # empty caches, set before numba is imported
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="nlqr-bench-numba-")
    os.environ["NLQR_CACHE_DIR"] = tempfile.mkdtemp(prefix="nlqr-bench-cache-")

    from numba.core import event

    own: collections.Counter[str] = collections.Counter()
    count: collections.Counter[str] = collections.Counter()
    stack: list[list[Any]] = []

    class Compiles(event.Listener):  # type: ignore[misc]
        def on_start(self, ev: Any) -> None:
            fn = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
            name = f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', '?')}"
            stack.append([name, time.perf_counter(), 0.0])

        def on_end(self, ev: Any) -> None:
            name, start, nested = stack.pop()
            spent = time.perf_counter() - start
            own[name] += spent - nested
            count[name] += 1
            if stack:
                stack[-1][2] += spent

    event.register("numba:compile", Compiles())
    llvm = event.RecordingListener()
    event.register("numba:llvm_lock", llvm)

    start = time.perf_counter()
    import nlqr

    car = nlqr.QuarterCar()
    nlqr.simulate(
        car, nlqr.SDREController(car, nlqr.sdw_cost(car)), nlqr.Bump(a=0.055), t_final=2.0
    )
    total = time.perf_counter() - start
    locked, opened = 0.0, 0.0
    for stamp, ev in llvm.buffer:
        if ev.is_start:
            opened = stamp
        else:
            locked += stamp - opened

    print(f"first compiled simulate, empty caches: {total:.1f} s (LLVM lock held {locked:.1f} s)")
    print("own compile time per function (s), the number of signatures compiled:")
    for name, seconds in own.most_common(args.top):
        print(f"{seconds:8.1f}  x{count[name]}  {name}")
    from nlqr.simulation import _loop

    passes: dict[str, float] = {}
    for cres in _loop.closed_loop.overloads.values():
        for rec in cres.metadata.get("llvm_pass_timings") or ():
            passes[rec.name[:60]] = rec.timings.get_total_time()
    for name, seconds in passes.items():
        print(f"closed_loop LLVM: {name}: {seconds:.1f} s")
    if args.json:
        figures = {
            "total_s": total,
            "llvm_lock_s": locked,
            "own_s": dict(own.most_common()),
            "signatures": dict(count),
            "closed_loop_llvm_passes_s": passes,
        }
        with open(args.json, "w") as fh:
            json.dump(figures, fh, indent=1)


if __name__ == "__main__":
    main()
