"""Where the sweep's cases run: local processes or a dask.distributed cluster.

Both executors pull cases one at a time from `take()` (which claims the case in the store, or
returns None when there is nothing left this sweep may run), hand every finished record to
`record(r)` in the calling process, and stop pulling once `should_stop()` is true. They return
the specs that could not be run because the infrastructure failed (a worker process died twice,
a dask task was lost): those are not recorded, so a rerun retries them.

Local: ``ProcessPoolExecutor`` with the spawn context, at most `workers` cases in flight (so an
interrupt loses only those), created only when there is a case to run. Every worker ends with
the process that started it (`end_with_parent`): a sweep killed with SIGKILL leaves no worker
computing for nobody.
Dask: a ``dask.distributed.Client`` (`connect_dask`); start the cluster's workers with
``--nthreads 1`` (a process runs one case at a time). Every case is submitted once it is claimed.
A dask cluster's processes are the cluster's: a LocalCluster's workers end with the process
that made the cluster (dask's nannies watch their parent), an external cluster outlives the sweep.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import signal

from scenarios.common.parent_death import end_with_parent   # the workers' watchdog
from scenarios.common.sweep_case import case_key, run_case
from scenarios.common.store import say

MAX_ATTEMPTS = 2   # a case whose worker process died this often is given up for this sweep


def _ignore_interrupts(parent=None):
    """Worker initializer: Ctrl-C reaches the whole process group; the workers leave it to the
    sweep's own process, which stops them (no traceback from every worker). The worker ends with
    the sweep's process `parent` (`end_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    end_with_parent(parent)


def run_pool(take, workers, record, should_stop, case_fn=run_case):
    """Run the cases from take() on at most `workers` local processes; returns the lost specs.
    case_fn: the picklable module-level function that runs one spec (default: the sweep's)."""
    ctx = mp.get_context("spawn")
    ex, inflight, retry, attempts, lost = None, {}, [], {}, []
    try:
        while True:
            while len(inflight) < workers and not should_stop():
                spec = retry.pop(0) if retry else take()
                if spec is None:
                    break
                if ex is None:
                    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                                initializer=_ignore_interrupts,
                                                initargs=(os.getpid(),))
                inflight[ex.submit(case_fn, spec)] = spec
            if not inflight:
                return lost
            done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
            broken = False
            for f in done:
                spec = inflight.pop(f)
                try:
                    r = f.result()
                except cf.process.BrokenProcessPool:
                    broken = True
                    k = case_key(spec)
                    attempts[k] = attempts.get(k, 0) + 1
                    (lost if attempts[k] >= MAX_ATTEMPTS else retry).append(spec)
                else:
                    record(r)
            if broken:   # the pool is unusable: rerun its other cases on a fresh one
                for spec in inflight.values():
                    retry.append(spec)
                inflight.clear()
                ex.shutdown(wait=False, cancel_futures=True)
                ex = None
    finally:
        if ex is not None:
            ex.shutdown(wait=not inflight, cancel_futures=True)


def connect_dask(address, timeout=5):
    """A dask.distributed Client of the scheduler at `address`. ImportError if dask.distributed
    is not installed, OSError (or TimeoutError) if the scheduler cannot be reached."""
    from dask.distributed import Client
    return Client(address, timeout=timeout)


def run_dask(take, client, record, should_stop, case_fn=run_case, key_fn=case_key,
             prefix="boglab-sweep"):
    """Run the cases from take() on the cluster of `client`; returns the lost specs. case_fn
    runs one spec, key_fn(spec) names its task (f"{prefix}-{key}")."""
    from dask.distributed import as_completed
    running = {}   # dask key -> (future, spec)
    ac = as_completed()

    def submit_more():
        while not should_stop():
            spec = take()
            if spec is None:
                return
            f = client.submit(case_fn, spec, key=f"{prefix}-{key_fn(spec)}", pure=False)
            running[f.key] = (f, spec)
            ac.add(f)

    submit_more()
    lost = []
    for f in ac:
        _, spec = running.pop(f.key)
        try:
            r = f.result()
        except Exception as err:  # noqa: BLE001 - infrastructure failure: not recorded
            say(f"sweep: a dask task failed ({type(err).__name__}: {err}); not recorded")
            lost.append(spec)
        else:
            record(r)
        if should_stop():
            client.cancel([g for g, _ in running.values()])
            break
        submit_more()
    return lost
