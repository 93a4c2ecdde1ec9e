"""
Run many encounters: a local process pool (default) or a dask.distributed cluster.

Work is split into chunks of encounter indices; a chunk generates each of its encounters from
(seed, index) and flies it under every configuration. A record depends only on (seed, index,
configuration), so the results (sorted by index, then configuration) are the same for any
worker count, chunk size or scheduler; only the wall-time fields differ
(:data:`uav_eval.lockstep.TIMING_FIELDS`).
"""

from concurrent.futures import ProcessPoolExecutor, as_completed
import os

from uav_common.procs import die_with_parent
from uav_eval.encounters import generate
from uav_eval.lockstep import BOUND, CONFIGURATIONS, NO_STRESS, run_encounter

DEFAULT_WORKERS = 2
DEFAULT_CHUNK = 5


def run_chunk(seed, indices, configs, stress=NO_STRESS):
    """Fly encounters (seed, i) for i in ``indices`` under each of ``configs``; list of dict."""
    from uav_eval.bound import bound_record

    out = []
    for i in indices:
        enc = generate(seed, i)
        for name in configs:
            out.append(bound_record(enc, stress) if name == BOUND else
                       run_encounter(enc, name, stress=stress))
    return out


def chunks(n, size):
    """Split range(n) into consecutive lists of at most ``size`` indices."""
    return [list(range(a, min(a + size, n))) for a in range(0, n, size)]


def _check(n, configs, workers, chunk):
    if int(n) != n or n < 1:
        raise ValueError(f'n must be an integer >= 1, got {n!r}')
    bad = [c for c in configs if c not in CONFIGURATIONS and c != BOUND]
    if bad or not configs:
        raise ValueError(f'configs={list(configs)!r}: unknown {bad}; expected names from '
                         f'{list(CONFIGURATIONS)}')
    if int(workers) != workers or workers < 1:
        raise ValueError(f'workers must be an integer >= 1, got {workers!r}')
    if int(chunk) != chunk or chunk < 1:
        raise ValueError(f'chunk must be an integer >= 1, got {chunk!r}')


def _sorted(records, configs):
    order = {c: j for j, c in enumerate(configs)}
    return sorted(records, key=lambda r: (r['index'], order[r['config']]))


def run_batch(n, seed=0, configs=tuple(CONFIGURATIONS), workers=DEFAULT_WORKERS,
              scheduler=None, chunk=DEFAULT_CHUNK, progress=None, stress=NO_STRESS):
    """
    Fly encounters 0 .. n-1 of ``seed`` under every configuration.

    Parameters
    ----------
    n : int
        Number of encounters, >= 1.
    seed : int
        Root seed.
    configs : sequence of str
        Configuration names (:data:`uav_eval.lockstep.CONFIGURATIONS`).
    workers : int
        Processes of the local pool (1: run in this process). Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Address of a dask.distributed scheduler (or a Client); the chunks are mapped on it.
    chunk : int
        Encounters per task.
    progress : callable, optional
        ``progress(done, total)`` after each finished chunk (encounters).
    stress : Stress
        Encounter stresses (sensor range, feed noise, dropouts, turning obstacles).

    Returns
    -------
    list of dict
        One record per (encounter, configuration), sorted by index then ``configs`` order.

    """
    configs = tuple(configs)
    _check(n, configs, workers, chunk)
    parts = chunks(int(n), int(chunk))
    tick = progress_tick(progress, n)
    if scheduler is not None:
        records = _run_dask(scheduler, seed, parts, configs, tick, stress)
    else:
        records = run_parts(run_chunk, parts, workers, tick, seed, configs=configs,
                            stress=stress)
    return _sorted(records, configs)


def progress_tick(progress, total):
    """Return ``tick(part)``: count the part's encounters, then ``progress(done, total)``."""
    done = [0]

    def tick(part):
        done[0] += len(part)
        if progress is not None:
            progress(done[0], int(total))

    return tick


def run_parts(task, parts, workers, tick, seed, **options):
    """
    Return the records of ``task(seed, part, **options)`` over ``parts``, in finishing order.

    In this process when ``workers`` is 1, else on a local pool of ``workers`` processes that
    none outlives (uav_common.procs.die_with_parent); ``tick(part)`` after each part. The one
    local scheduler of the single-UAV and the fleet evaluations.
    """
    records = []
    if int(workers) == 1:
        for part in parts:
            records.extend(task(seed, part, **options))
            tick(part)
        return records
    with ProcessPoolExecutor(max_workers=int(workers), initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(task, seed, part, **options): part for part in parts}
        for fut in as_completed(futures):
            records.extend(fut.result())
            tick(futures[fut])
    return records


def _run_dask(scheduler, seed, parts, configs, tick, stress):
    from distributed import Client
    from distributed import as_completed as dask_completed

    own = not hasattr(scheduler, 'map')
    client = Client(scheduler) if own else scheduler
    try:
        futures = client.map(run_chunk, [seed] * len(parts), parts, [configs] * len(parts),
                             [stress] * len(parts), pure=False)
        index = {f.key: p for f, p in zip(futures, parts, strict=True)}
        records = []
        for fut in dask_completed(futures):
            records.extend(fut.result())
            tick(index[fut.key])
        return records
    finally:
        if own:
            client.close()


def cpu_count():
    """Return the number of CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not on Linux
        return os.cpu_count() or 1
