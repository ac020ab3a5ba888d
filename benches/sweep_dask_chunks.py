"""Dask's sweep rate against the chunk size: 32 helix presets on a 2-worker `LocalCluster`
(`benches/sweep.py`'s), 4 runs per chunk with and without the trajectory digest, then 8 and 16
without, one round each after a warm-up.

    .venv/bin/python benches/sweep_dask_chunks.py
"""

from __future__ import annotations

import time

import pathfollow as pf
from sweep import dask_cluster


def main() -> None:
    experiments = [pf.experiments.helix().replace(seed=seed) for seed in range(32)]
    with dask_cluster(2) as executor:
        pf.sweep(experiments[:4], executor=executor, threads=1, chunk_size=2, progress=False)
        for chunk, digest in ((4, True), (4, False), (8, False), (16, False)):
            start = time.perf_counter()
            pf.sweep(experiments, executor=executor, threads=1, chunk_size=chunk,
                     progress=False, digest=digest)
            rate = len(experiments) / (time.perf_counter() - start)
            print(f"  {chunk:2d} runs per chunk, digest {'on ' if digest else 'off'}: {rate:5.1f} runs/s")


if __name__ == "__main__":
    main()
