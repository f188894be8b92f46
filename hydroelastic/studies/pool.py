"""The one pool of the toolkit: jobs on local processes or a dask.distributed cluster.

Every study that runs more than one co-simulation (RAO sweeps, sea states,
the coupling laboratory) maps its jobs with :func:`run_jobs`.  Without a
scheduler the jobs run on a local :class:`~concurrent.futures.ProcessPoolExecutor`
(fork start where the platform has it: the workers inherit the loaded
databases and FMU paths, no start-up imports; OpenBLAS is set to one thread per
worker, since two workers with two BLAS threads each on two cores spin against
each other).  With ``scheduler`` (an address ``tcp://host:8786`` or a
``dask.distributed.Client``) the same job functions are mapped on the cluster.
The results are the same numbers either way (same code, same inputs; tested).
"""
from __future__ import annotations

import ctypes
import logging
import os
from concurrent.futures import ProcessPoolExecutor, as_completed

LOG = logging.getLogger(__name__)

_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_thread_blas() -> bool:
    """Set the loaded OpenBLAS to one thread (process-level parallelism); True if done."""
    done = False
    try:
        with open("/proc/self/maps") as fh:
            libs = {parts[-1] for parts in (line.split() for line in fh)
                    if len(parts) >= 6 and "openblas" in parts[-1].lower() and ".so" in parts[-1]}
    except OSError:
        return False
    for path in libs:
        if not path.startswith("/"):
            continue
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                     "openblas_set_num_threads64_", "openblas_set_num_threads"):
            f = getattr(lib, name, None)
            if f is not None:
                f(ctypes.c_int(1))
                done = True
                break
    return done


def _init_worker():
    os.environ.update({k: "1" for k in _THREAD_VARS})
    single_thread_blas()


def _client(scheduler):
    if scheduler is None:
        return None
    try:
        from dask.distributed import Client
    except ImportError as err:   # pragma: no cover - dask is an optional dependency
        raise RuntimeError("--scheduler needs dask.distributed: pip install "
                           "'hydroelastic[cluster]'") from err
    if isinstance(scheduler, Client):
        return scheduler
    return Client(scheduler)


def run_jobs(fn, jobs, *, scheduler=None, processes: int = 2, progress=None,
             cost=None, on_result=None) -> list:
    """``[fn(job) for job in jobs]`` on a local process pool or a dask cluster.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers).
    cost : callable, optional
        ``cost(job)`` orders the submission, most expensive first (better load
        balance); the results are returned in the order of ``jobs`` whatever it is.
    progress : callable, optional
        Called with the finished fraction after each job.
    on_result : callable, optional
        ``on_result(index, result)`` in the parent as soon as a job finishes (to
        write it to disk before the others end).
    """
    jobs = list(jobs)
    order = sorted(range(len(jobs)), key=lambda k: -cost(jobs[k])) if cost else list(
        range(len(jobs)))
    out = [None] * len(jobs)
    done = 0

    def finished(k, value):
        nonlocal done
        out[k] = value
        done += 1
        if on_result is not None:
            on_result(k, value)
        if progress:
            progress(done / len(jobs))

    client = _client(scheduler)
    if client is not None:
        from dask.distributed import as_completed as dask_completed
        own = not hasattr(scheduler, "submit")
        try:
            futures = {client.submit(fn, jobs[k], pure=False): k for k in order}
            for fut in dask_completed(list(futures)):
                finished(futures[fut], fut.result())
        finally:
            if own:
                client.close()
        return out
    if processes > 1 and len(jobs) > 1:
        import multiprocessing as mp
        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
        with ProcessPoolExecutor(max_workers=min(processes, len(jobs)), mp_context=ctx,
                                 initializer=_init_worker) as ex:
            futures = {ex.submit(fn, jobs[k]): k for k in order}
            for fut in as_completed(futures):
                finished(futures[fut], fut.result())
        return out
    for k in order:
        finished(k, fn(jobs[k]))
    return out
