"""The CPUs brickwork may use, and keeping the building process single-threaded.

manifold3d runs its booleans on a TBB thread pool, and numpy / scipy on BLAS thread pools,
sized from the process's CPU affinity when they first start. brickwork forks worker
processes (the units, the print job, the check) that inherit the parent's memory; a forked
child of a process whose TBB pool has threads hangs in its first parallel boolean, waiting
for threads that were not forked (seen: a check worker stuck in a futex inside manifold3d).
So the process that forks keeps itself on one CPU while it works (:func:`single_cpu`):
its pools then start without threads, its children are safe, and each child is put on a
CPU of its own (:func:`pin_worker`) from :data:`ALL`, the CPUs read before any pinning.
"""

from __future__ import annotations

import contextlib
import os


def _allowed() -> tuple:
    try:
        return tuple(sorted(os.sched_getaffinity(0)))
    except AttributeError:      # no affinity on this platform
        return ()


ALL: tuple = _allowed()     # the CPUs this process could use when brickwork was imported


def count() -> int:
    """How many CPUs brickwork's worker processes may spread over."""
    return max(1, len(ALL) or os.cpu_count() or 1)


@contextlib.contextmanager
def _affinity(cpus):
    """Run the block on ``cpus`` (a set), then restore the affinity; where the affinity cannot
    be set, the block runs as it is."""
    before = _allowed()
    try:
        os.sched_setaffinity(0, cpus)
    except OSError:
        yield
        return
    try:
        yield
    finally:
        try:
            os.sched_setaffinity(0, set(before))
        except OSError:
            pass


@contextlib.contextmanager
def single_cpu():
    """Run the block on one CPU (the first of those the process may use), then restore the
    affinity.

    Thread pools started inside the block (TBB's, BLAS's) have no threads for the rest of
    the process's life, which is what makes forking workers safe. Nested blocks and a
    process already on one CPU change nothing."""
    now = _allowed()
    if len(ALL) < 2 or len(now) < 2:
        yield
        return
    with _affinity({now[0]}):
        yield


@contextlib.contextmanager
def all_cpus():
    """Run the block on every CPU of :data:`ALL`, then restore the affinity: for starting
    processes that are spawned (a fresh interpreter inherits nothing of this one but its
    affinity, so nothing to hang on), such as a Dask ``LocalCluster``'s workers."""
    if len(ALL) < 2 or set(_allowed()) == set(ALL):
        yield
        return
    with _affinity(set(ALL)):
        yield


def pin_worker(index: int | None = None) -> None:
    """Put this (forked) worker process on a CPU of its own: :data:`ALL`[index], by default
    the index of the worker in its pool."""
    if len(ALL) < 2:
        return
    if index is None:
        import multiprocessing as mp

        identity = mp.current_process()._identity
        index = identity[0] - 1 if identity else 0
    try:
        os.sched_setaffinity(0, {ALL[index % len(ALL)]})
    except OSError:
        pass


__all__ = ["ALL", "count", "single_cpu", "all_cpus", "pin_worker"]
