"""Dask's sweep rate against the chunk size, and where a Dask sweep's time goes: 32 helix
presets on a 2-worker `LocalCluster` (`benches/sweep.py`'s).

    .venv/bin/python benches/sweep_dask_chunks.py

1. The rate at 4 runs per chunk with and without the trajectory digest, then 8 and 16 without,
   one round each after a warm-up.
2. `simulate_many` on 8 runs timed inside the workers (a function submitted to each, one
   worker alone and then both at once) against the same in this process: what a run costs
   in a Dask worker.
3. A 32-run sweep (4 per chunk, with the digest) under Dask's task stream: the span of the
   tasks' compute against the sweep's wall time, and the compute time per run.
"""

from __future__ import annotations

import time

import distributed

import pathfollow as pf
from sweep import dask_cluster


def timed_runs(count: int) -> float:
    """Wall time (ms) per run of `simulate_many` on `count` helix presets, best of 3."""
    experiments = [pf.experiments.helix().replace(seed=seed) for seed in range(count)]
    pf.simulate_many(experiments[:2], threads=1)
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        pf.simulate_many(experiments, threads=1)
        best = min(best, time.perf_counter() - start)
    return best / count * 1e3


def main() -> None:
    experiments = [pf.experiments.helix().replace(seed=seed) for seed in range(32)]
    print(f"in this process: {timed_runs(8):.1f} ms per run")
    with dask_cluster(2) as executor:
        pf.sweep(experiments[:4], executor=executor, threads=1, chunk_size=2, progress=False)
        for chunk, digest in ((4, True), (4, False), (8, False), (16, False)):
            start = time.perf_counter()
            pf.sweep(experiments, executor=executor, threads=1, chunk_size=chunk,
                     progress=False, digest=digest)
            rate = len(experiments) / (time.perf_counter() - start)
            print(f"  {chunk:2d} runs per chunk, digest {'on ' if digest else 'off'}: {rate:5.1f} runs/s")
        client = executor._client  # type: ignore[attr-defined]
        workers = list(client.scheduler_info()["workers"])
        alone = client.submit(timed_runs, 8, pure=False, workers=workers[:1]).result()
        both = client.gather([client.submit(timed_runs, 8, pure=False, workers=[w])
                              for w in workers])
        print(f"inside a worker: {alone:.1f} ms per run alone,"
              f" {' and '.join(f'{t:.1f}' for t in both)} ms with both workers busy")
        with distributed.get_task_stream(client) as stream:
            start = time.perf_counter()
            pf.sweep(experiments, executor=executor, threads=1, chunk_size=4, progress=False,
                     digest=True)
            wall = time.perf_counter() - start
        computes = [s for task in stream.data for s in task["startstops"]
                    if s["action"] == "compute"]
        span = max(s["stop"] for s in computes) - min(s["start"] for s in computes)
        busy = sum(s["stop"] - s["start"] for s in computes)
        print(f"a 32-run sweep: {wall:.2f} s, of which the tasks' compute spans {span:.2f} s;"
              f" {busy / len(experiments) * 1e3:.1f} ms of compute per run (digest included)")


if __name__ == "__main__":
    main()
