"""The Dask cluster the sweeps, the tuning and the paper's parallel study run on: a
LocalCluster of one-thread worker processes, or an existing cluster at `--scheduler`; its
closing (killing the workers after a signal) and the workers' warm-up (docs/sweeps.md).

It stands a floor below the sweep runner (`pa10_drake.layout`), beside the benchmarks, so the
paper's study (on the runner's floor) can use it.
"""

from __future__ import annotations

import os

from pa10_drake.common.config_check import ConfigError

# Each worker is one process with one thread; its BLAS must not start more.
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "OPENBLAS_NUM_THREADS": "1"}
WORKER_WAIT = 60.0  # [s] how long --scheduler waits for a first worker


def _FirstLine(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0] if text else ''}"


def _Client(workers: int | None, scheduler: str | None):
    """(client, cluster or None): an existing cluster at `scheduler` or a LocalCluster."""
    import logging

    from dask.distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as e:
            raise ConfigError(f"--scheduler: cannot reach {scheduler} ({_FirstLine(e)}); "
                              f"start one with `dask scheduler` (docs/sweeps.md)") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except TimeoutError:
            client.close()
            raise ConfigError(f"--scheduler: no worker joined {scheduler} within "
                              f"{WORKER_WAIT:g} s; start some with `dask worker {scheduler} "
                              f"--nthreads 1` (docs/sweeps.md)") from None
        return client, None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, env=dict(SINGLE_THREAD_ENV))
    return Client(cluster), cluster


def _Close(client, cluster, kill: bool = False) -> None:
    """Closes the client and a LocalCluster; `kill` (after a signal) first kills this
    process's multiprocessing children — the LocalCluster's workers, started or starting —
    whose runs are abandoned: a graceful close waits ~4 s for a worker inside a simulation
    step, the kill takes milliseconds."""
    if kill:
        import multiprocessing

        for child in multiprocessing.active_children():
            child.kill()
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


def _WarmUp() -> bool:
    """Imports Drake and the runner in a worker before the first cell."""
    import pa10_drake.simulation.runner  # noqa: F401

    return True


