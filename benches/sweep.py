"""Sweep throughput of `pathfollow.sweep`: runs per second of N seeded helix presets (the whole
preset each; the real-time factor uses the runs' mean simulated time) on each executor, best of R
rounds:

- in process (`executor=None`), rayon on 1 thread and on every core;
- a process pool of 1 and of 2 workers (spawn; one rayon thread per task);
- a Dask `LocalCluster` of 2 worker processes of one thread (needs `pathfollow[dask]`);
- Ray on 2 CPUs (needs `pathfollow[ray]`; its start-up, ~15 s, is not timed).

Then the sweep's own cost: CPU time (this process, so fair on a loaded machine) of a run
(`simulate_many`, one thread) and of making its row (`row_of`: the table, the counters), without
and with the trajectory digest (`digest=True`: the recorded columns copied out and hashed).

Each executor is started and warmed up (one chunk per worker) before it is timed, so the
figures are the steady rate of a long sweep, not the start-up. Every executor's rows are
checked equal to the in-process rows (the trajectory digests).

    .venv/bin/python benches/sweep.py [N] [R]
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import pathfollow as pf
from pathfollow.sweep import SweepResult


def rate(
    experiments: list[pf.Experiment],
    rounds: int,
    executor: concurrent.futures.Executor | None,
    threads: int | None,
    chunk_size: int,
) -> tuple[float, SweepResult]:
    best = float("inf")
    result = None
    for _ in range(rounds):
        start = time.perf_counter()
        result = pf.sweep(experiments, executor=executor, threads=threads, chunk_size=chunk_size,
                          progress=False, digest=True)
        best = min(best, time.perf_counter() - start)
    assert result is not None
    return len(experiments) / best, result


@contextmanager
def process_pool(workers: int) -> Iterator[concurrent.futures.Executor]:
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
        yield pool


@contextmanager
def dask_cluster(workers: int) -> Iterator[concurrent.futures.Executor]:
    import distributed

    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            yield client.get_executor()


@contextmanager
def ray_cluster(cpus: int) -> Iterator[concurrent.futures.Executor]:
    import ray

    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    try:
        yield pf.RayExecutor(num_cpus=1)
    finally:
        ray.shutdown()


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    cores = os.cpu_count() or 1
    experiments = [pf.experiments.helix().replace(seed=seed) for seed in range(n)]
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"python {platform.python_version()}, pathfollow {pf.__version__}, {cores} cores,"
          f" load average {load}")
    print(f"{n} helix presets (seeds 0..{n - 1}, the whole preset each), best of {rounds}")
    reference = None
    cases: list[tuple[str, Callable[[], Any], int | None, int]] = [
        ("in process, 1 thread", lambda: nullcontext(), 1, n),
        (f"in process, {cores} threads", lambda: nullcontext(), None, n),
        ("process pool, 1 worker", lambda: process_pool(1), 1, 4),
        ("process pool, 2 workers", lambda: process_pool(2), 1, 4),
        ("Dask LocalCluster, 2 workers", lambda: dask_cluster(2), 1, 4),
        ("Ray, 2 CPUs", lambda: ray_cluster(2), 1, 4),
    ]
    for label, start, threads, chunk in cases:
        try:
            context = start()
            executor = context.__enter__()
        except ImportError as e:
            print(f"  {label:<30} skipped: {e}")
            continue
        try:
            # Warm-up: the workers import pathfollow and run a first chunk.
            pf.sweep(experiments[:4], executor=executor, threads=threads, chunk_size=2,
                     progress=False)
            runs_per_second, result = rate(experiments, rounds, executor, threads, chunk)
        finally:
            context.__exit__(None, None, None)
        if reference is None:
            reference = result
        same = list(result["digest"]) == list(reference["digest"])
        real_time = runs_per_second * float(result["time"].mean())
        print(f"  {label:<30} {runs_per_second:6.1f} runs/s"
              f" ({real_time:7.0f}x real time){'' if same else '  ROWS DIFFER'}")
    overhead(experiments, rounds)


def overhead(experiments: list[pf.Experiment], rounds: int) -> None:
    """CPU time of a run and of its row (fresh results each round: the digest reads the columns,
    which a result makes on first access)."""
    from pathfollow.sweep import row_of

    run = row = hashed = float("inf")
    n = len(experiments)
    for _ in range(rounds):
        start = time.process_time()
        results = pf.simulate_many(experiments, threads=1)
        run = min(run, (time.process_time() - start) / n)
        start = time.process_time()
        for k, (e, r) in enumerate(zip(experiments, results)):
            row_of(k, e, r)
        row = min(row, (time.process_time() - start) / n)
        start = time.process_time()
        for k, (e, r) in enumerate(zip(experiments, results)):
            row_of(k, e, r, digest=True)
        hashed = min(hashed, (time.process_time() - start) / n)
    print(f"  CPU per run (simulate_many, 1 thread): {1e3 * run:.1f} ms; per row: {1e3 * row:.2f} ms"
          f" ({100 * row / run:.1f} %), with the digest: {1e3 * hashed:.2f} ms"
          f" ({100 * hashed / run:.1f} %)")


@contextmanager
def nullcontext() -> Iterator[None]:
    yield None


if __name__ == "__main__":
    main()
