"""``fork_map``: a function over items in forked worker processes, results in the items' order.

The print job's per-unit work (orientation) and per-plate work (3MF files) is
independent from unit to unit and plate to plate; the workers are forked, so they
inherit the caller's state (the model, the folder) and only the items and results
travel. The results are those of a plain loop, in the same order: the files written
do not depend on the number of workers.
"""

from __future__ import annotations

import multiprocessing as mp

_JOB = None   # (fn, items) of the running map, inherited by forked workers


def _run(span):
    fn, items = _JOB
    return [fn(x) for x in items[span[0]:span[1]]]


def fork_map(fn, items, workers: int = 1, chunks_per_worker: int = 4) -> list:
    """``[fn(x) for x in items]``, on ``workers`` forked processes when there is more than one.

    ``fn`` may be any callable (a closure too: it is inherited, not pickled); its results
    must pickle. An exception in ``fn`` is raised here as it is.
    """
    global _JOB
    items = list(items)
    workers = max(1, min(int(workers or 1), len(items)))
    if workers == 1:
        return [fn(x) for x in items]
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool

    from brickwork.errors import GeometryError

    parts = min(len(items), workers * chunks_per_worker)
    size, extra = divmod(len(items), parts)
    spans, start = [], 0
    for k in range(parts):
        end = start + size + (1 if k < extra else 0)
        spans.append((start, end))
        start = end
    _JOB = (fn, items)
    try:
        with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as ex:
            try:
                return [r for part in ex.map(_run, spans) for r in part]
            except BrokenProcessPool:
                raise GeometryError(None, "a worker process died (killed, or out of memory) while "
                                          "writing the print job") from None
    finally:
        _JOB = None


__all__ = ["fork_map"]
