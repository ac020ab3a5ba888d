"""Instruction counts of ``Controller.step_many`` and of a loop of ``Controller.step``, without
numba (whose import alone costs ~5 G instructions under valgrind).

    OPENBLAS_NUM_THREADS=1 PYTHONHASHSEED=0 valgrind --tool=callgrind \\
        .venv/bin/python benches/step_many_count.py MODE COUNT

The poses are ``benches/harness.py``'s ``bench(20000)``, built the same way in every run, so
the difference of the totals of two runs is the work of the extra poses:

- ``batch N``: ``step_many`` on the first N poses (after a warm-up call on 100);
- ``step N``: ``Controller.step`` on each of the first N poses, from a Python loop;
- ``small R`` / ``small_all R``: R calls of ``step_many`` on the first 100 poses (each after
  ``reset()``), ``small_all`` also reading every column (``as_dict()``); per-call costs included;
- ``loop100 R``: R loops of ``step`` over the first 100 poses (each after ``reset()``).

Instructions per pose: (total(N=20000) - total(N=10000)) / 10000 for ``batch`` and ``step``,
(total(R=200) - total(R=100)) / (100 * 100) for the others. ``OPENBLAS_NUM_THREADS=1``: numpy's
OpenBLAS threads otherwise spin while the program runs and add a varying ~1,000 instructions
per pose to the totals; ``PYTHONHASHSEED=0`` and the garbage collector off (after the poses are
built) keep the interpreter's work the same run to run. The inclusive count of
``__pymethod_step_many__`` (``callgrind_annotate --inclusive=yes``) gives the call alone.
"""

from __future__ import annotations

import argparse
import gc

from harness import bench

MODES = ("batch", "step", "small", "small_all", "loop100")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mode", choices=MODES)
    p.add_argument("count", type=int, help="poses (batch, step) or calls (small, small_all, loop100)")
    args = p.parse_args()
    b = bench(20000)
    gc.disable()  # a collection (it walks the 20000 poses) would fall in one run and not the other
    core, n = b.core, args.count
    if args.mode == "batch":
        core.step_many(b.positions[:100], b.axes[:100], b.times[:100])
        core.reset()
        core.step_many(b.positions[:n], b.axes[:n], b.times[:n])
    elif args.mode == "step":
        step = core.step
        for pose in b.poses[:n]:
            step(pose)
    elif args.mode in ("small", "small_all"):
        positions, axes, times = b.positions[:100], b.axes[:100], b.times[:100]
        for _ in range(n):
            core.reset()
            batch = core.step_many(positions, axes, times)
            if args.mode == "small_all":
                batch.as_dict()
    else:
        poses = b.poses[:100]
        for _ in range(n):
            core.reset()
            for pose in poses:
                core.step(pose)


if __name__ == "__main__":
    main()
