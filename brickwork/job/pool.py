"""``fork_map``: a function over items in forked worker processes, results in the items' order.

The print job's per-unit work (orientation) and per-plate work (3MF files) is
independent from unit to unit and plate to plate; the workers are forked, so they
inherit the caller's state (the model, the folder) and only the items and results
travel. The results are those of a plain loop, in the same order: the files written
do not depend on the number of workers.
"""

from __future__ import annotations

import multiprocessing as mp

_JOBS: dict = {}   # token -> (fn, items) of the running maps, inherited by forked workers
_TOKENS = iter(range(1 << 62))


def _run(span):
    token, start, end = span
    fn, items = _JOBS[token]
    return [fn(x) for x in items[start:end]]


def run_job(job):
    """Call a zero-argument job (``fork_map(run_job, jobs)`` runs a list of them)."""
    return job()


def fork_map(fn, items, workers: int = 1, chunks_per_worker: int = 4) -> list:
    """``[fn(x) for x in items]``, on ``workers`` forked processes when there is more than one.

    ``fn`` may be any callable (a closure too: it is inherited, not pickled); its results
    must pickle. An exception in ``fn`` is raised here as it is.
    """
    return fork_start(fn, items, workers, chunks_per_worker)()


def fork_start(fn, items, workers: int = 1, chunks_per_worker: int = 4):
    """Start ``fork_map(fn, items, workers, chunks_per_worker)`` and return a function that waits
    for it and returns its results, so that the caller can do other work in the meantime.

    The workers are forked here, so they see the state of this moment; they take the chunks
    in order, each the next one when it is free (put the longest items first). With one
    worker nothing runs until the returned function is called.
    """
    items = list(items)
    workers = max(1, min(int(workers or 1), len(items)))
    if workers == 1:
        return lambda: [fn(x) for x in items]
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool

    from brickwork.errors import GeometryError

    parts = min(len(items), workers * chunks_per_worker)
    size, extra = divmod(len(items), parts)
    token = next(_TOKENS)
    spans, start = [], 0
    for k in range(parts):
        end = start + size + (1 if k < extra else 0)
        spans.append((token, start, end))
        start = end
    _JOBS[token] = (fn, items)
    from brickwork.cpus import pin_worker

    # forked from a process kept on one CPU (brickwork.cpus.single_cpu), each on a CPU of its own
    ex = cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("fork"), initializer=pin_worker)
    try:
        futures = [ex.submit(_run, span) for span in spans]    # forks every worker at the first
    except BaseException:
        ex.shutdown(cancel_futures=True)
        _JOBS.pop(token, None)
        raise

    def wait() -> list:
        try:
            with ex:
                try:
                    return [r for f in futures for r in f.result()]
                except BrokenProcessPool:
                    raise GeometryError(None, "a worker process died (killed, or out of memory) while "
                                              "writing the print job") from None
                except BaseException:
                    for f in futures:
                        f.cancel()
                    raise
        finally:
            _JOBS.pop(token, None)

    return wait


__all__ = ["fork_map", "fork_start", "run_job"]
