"""Campaigns of independent simulations on Dask (``dask.distributed``).

Gap-diagnosis validation and design optimisation run thousands of independent twin
simulations. They go through one engine: a Dask cluster — a local one by default (processes on
this machine, bound to 127.0.0.1, no dashboard), or an existing cluster given by the address of
its scheduler (``tcp://host:8786``), which may span several machines.

Reproducibility: a task carries everything it needs (its own seed included), so the result of
a campaign does not depend on how many workers ran it or in which order; :func:`run_tasks` with
``workers=0`` runs the same tasks serially in this process.

Data moved: ``shared`` objects (recordings, parameter sets) are scattered to the workers once
(broadcast) and every task receives them as arguments, so a ride of 10 minutes at 500 Hz
(2.4 MB) crosses the network once per worker, not once per task. ``setup`` runs once on every
worker before the first task: pass :func:`seat_twin.model.stepper.warm_up` so each worker
compiles or loads the numba stepper once.
"""
from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from seat_twin.errors import ParameterError

#: what ``workers=None`` means: every core of this machine
DEFAULT_WORKERS = os.cpu_count() or 1


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None,
                setup: Callable[[], Any] | None = None) -> Iterator[Any]:
    """Open a ``dask.distributed.Client`` on a new local cluster or an existing scheduler.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (one thread each; default: every core). Ignored
        when ``scheduler`` is given.
    scheduler : str, optional
        Address of an existing scheduler (e.g. ``tcp://10.0.0.5:8786``).
    setup : callable, optional
        Run once on every worker before use (e.g. the stepper's ``warm_up``).

    Yields
    ------
    distributed.Client
        Closed (and the local cluster shut down) on exit.

    Raises
    ------
    ParameterError
        ``workers`` < 1.
    OSError
        The scheduler cannot be reached (the message names the address).
    """
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout='20s')
        except OSError as exc:
            raise OSError(f'Dask scheduler {scheduler!r} cannot be reached: {exc}') from exc
        cluster = None
    else:
        n = DEFAULT_WORKERS if workers is None else int(workers)
        if n < 1:
            raise ParameterError(f'workers must be >= 1 for a local cluster, got {workers!r}',
                                 quantity='workers')
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host='127.0.0.1', dashboard_address=None,
                               silence_logs=40)   # logging.ERROR
        client = Client(cluster)
    try:
        if setup is not None:
            client.run(setup)
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_tasks(fn: Callable[..., Any], tasks: Sequence[Any], *, shared: dict[str, Any] | None = None,
              workers: int | None = None, scheduler: str | None = None, client: Any = None,
              setup: Callable[[], Any] | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[Any]:
    """Run ``fn(task, **shared)`` for every task; return the results in task order.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers).
    tasks : sequence
        One picklable description per task, each complete (seed included).
    shared : dict, optional
        Keyword arguments common to every task (recordings, parameters), sent to each worker
        once. A value that is already a ``distributed.Future`` (scattered by the caller for
        several campaigns on one client) is passed on as it is, not scattered again.
    workers : int, optional
        0 = serial in this process; otherwise the size of a new local cluster (default: every
        core). Ignored when ``client`` or ``scheduler`` is given.
    scheduler : str, optional
        Address of an existing Dask scheduler.
    client : distributed.Client, optional
        A client to reuse (several campaigns on one cluster).
    setup : callable, optional
        Run once on every worker of a new cluster (or in this process when serial).
    progress : callable, optional
        ``progress(done, total)`` after every finished task (from the futures, in completion
        order).

    Returns
    -------
    list
        ``fn``'s result for each task, in the order of ``tasks``.
    """
    shared = dict(shared or {})
    total = len(tasks)
    if client is None and not scheduler and workers == 0:
        from threadpoolctl import threadpool_limits

        if setup is not None:
            setup()
        out = []
        # single-threaded BLAS/OpenMP, as in a Dask worker (its nanny sets OMP_NUM_THREADS,
        # OPENBLAS_NUM_THREADS, MKL_NUM_THREADS to 1): a threaded BLAS sums in another order,
        # and a serial run must give a cluster's numbers bit for bit
        with threadpool_limits(limits=1):
            for i, task in enumerate(tasks):
                out.append(fn(task, **shared))
                if progress is not None:
                    progress(i + 1, total)
        return out
    if client is None:
        with dask_client(workers, scheduler, setup) as own:
            return run_tasks(fn, tasks, shared=shared, client=own, progress=progress)
    from dask.distributed import Future, as_completed

    scattered = {k: v if isinstance(v, Future) else client.scatter(v, broadcast=True)
                 for k, v in shared.items()}
    futures = [client.submit(fn, task, **scattered, pure=False) for task in tasks]
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Any] = [None] * total
    done = 0
    for fut in as_completed(futures):
        results[index[fut.key]] = fut.result()
        done += 1
        if progress is not None:
            progress(done, total)
    return results


__all__ = ['DEFAULT_WORKERS', 'dask_client', 'run_tasks']
