"""The units of a build on a Dask distributed cluster (``brickwork build --scheduler``).

The build's tiles of cells (``pipeline._tiles``) are the tasks: one task per
tile, never one per unit. The design and its surface are pickled once
(cloudpickle: some surfaces hold closures), scattered to every worker with
``broadcast=True``, and each worker process builds the ``Model`` from them
once, keyed by the payload's SHA-256, then reuses it for every tile it gets.

A worker runs the same ``pipeline._build_batch`` as a local build, into a
temporary folder of its own, and sends the STL files' bytes back with the
tile's manifest lines; the building process writes them into its own
temporary output folder. Nothing on the cluster needs the building machine's
filesystem, and the files are the bytes a local build writes.

Workers must have the same brickwork (and its pinned dependencies) installed.
A worker process builds one tile at a time (the model is per process), so
start workers with one thread each: ``dask worker ADDRESS --nthreads 1 --nworkers N``.

Dask is optional: ``pip install brickwork[dask]``.
"""

from __future__ import annotations

import collections
import hashlib
import itertools
import os
import tempfile
import threading
import time
from pathlib import Path

from brickwork import __version__
from brickwork.errors import DesignError, GeometryError, OutputError

KEY = "--scheduler"
INSTALL = "pip install brickwork[dask]"

# --- on the workers ----------------------------------------------------------------------
_MODELS: dict = {}          # payload digest -> Model, one per worker process
_LOCK = threading.Lock()    # the model's per-tile caches and pipeline._MODEL are per process


def _worker_version() -> str:
    return __version__


def _model_for(payload: bytes, digest: str):
    model = _MODELS.get(digest)
    if model is None:
        import cloudpickle

        from brickwork.model import Model

        design, surface = cloudpickle.loads(payload)
        _MODELS.clear()               # one build's model at a time
        model = _MODELS[digest] = Model(design, surface)
    return model


def _run_tile(payload: bytes, digest: str, cells) -> tuple[list, list]:
    """Worker task: build one tile; returns (UnitLine list, [(file name, STL bytes), ...])."""
    from brickwork import pipeline

    with _LOCK:
        pipeline._MODEL = _model_for(payload, digest)
        with tempfile.TemporaryDirectory(prefix="brickwork-dask-") as d:
            lines = pipeline._build_batch((d, [tuple(c) for c in cells]))
            files = [(name, (Path(d) / name).read_bytes()) for name in sorted(os.listdir(d))]
    return lines, files


# --- in the building process -------------------------------------------------------------
def _import():
    try:
        import cloudpickle
        import distributed
    except ImportError as exc:
        raise DesignError(KEY, f"running on a Dask cluster needs Dask, which is not installed ({exc.name}): "
                               f"{INSTALL}") from None
    return distributed, cloudpickle


class DaskSession:
    """A connected ``distributed.Client`` (and the ``LocalCluster`` it started, for ``local``)."""

    def __init__(self, scheduler: str, workers: int | None = None, timeout: float | None = None):
        distributed, self._cloudpickle = _import()
        self.scheduler = scheduler
        self.cluster = None
        self.client = None
        try:
            if scheduler == "local":
                from brickwork.cpus import all_cpus

                n = max(1, workers or os.cpu_count() or 1)
                with all_cpus():    # spawned workers: on every CPU, not on the one the build keeps to
                    self.cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                            dashboard_address=":0")
                self.client = distributed.Client(self.cluster)
            else:
                if "://" not in scheduler or scheduler.startswith(("http://", "https://")):
                    raise DesignError(KEY, f"{scheduler!r} is not a Dask scheduler address: expected "
                                           "tcp://HOST:PORT (or tls://..., or 'local' for a LocalCluster)")
                extra = {} if timeout is None else {"timeout": timeout}     # else distributed.comm.timeouts.connect
                self.client = distributed.Client(scheduler, set_as_default=False, **extra)
        except DesignError:
            self.close()
            raise
        except (OSError, ValueError, TypeError) as exc:     # refused, timed out, unknown protocol
            self.close()
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise DesignError(KEY, f"cannot reach the Dask scheduler at {scheduler} ({reason}); check the "
                                   "address and that 'dask scheduler' is running there; nothing was written") from None
        try:
            if not self.client.nthreads():
                self.client.wait_for_workers(1, timeout=timeout or 30)
            versions = self.client.run(_worker_version)
        except (OSError, TimeoutError) as exc:
            self.close()
            raise DesignError(KEY, f"the Dask scheduler at {scheduler} has no workers ({exc}); start some with "
                                   f"'dask worker {scheduler} --nthreads 1'; nothing was written") from None
        except ImportError as exc:
            self.close()
            raise DesignError(KEY, f"the Dask workers of {scheduler} cannot import brickwork ({exc}); install "
                                   f"brickwork {__version__} on every worker") from None
        other = sorted({v for v in versions.values() if v != __version__})
        if other:
            self.close()
            raise DesignError(KEY, f"the Dask workers of {scheduler} run brickwork {', '.join(other)}, this build "
                                   f"is brickwork {__version__}: install the same version everywhere")

    @property
    def threads(self) -> int:
        """Threads over the cluster's workers (tasks that can run at once)."""
        return max(1, sum(self.client.nthreads().values()))

    def close(self) -> None:
        client, cluster, self.client, self.cluster = self.client, self.cluster, None, None
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def results_on_dask(batches, model, scheduler, deadline=None, max_seconds=None, workers=None):
    """Worker results of ``batches`` in order, like ``pipeline._results``, built on a Dask cluster.

    Parameters
    ----------
    batches : list of (units_dir, cells)
        ``units_dir`` is the local folder the STL files are written into.
    model : Model
        The build's model; its design and surface are sent once to every worker.
    scheduler : str or DaskSession
        ``tcp://HOST:PORT``, ``local`` (a ``LocalCluster`` of ``workers`` processes), or a session
        that this generator then owns and closes.
    deadline : float or None
        ``time.perf_counter()`` time past which the build stops with LimitError.

    A generator: ``close()`` cancels the tasks in flight and closes the session.
    """
    session = scheduler if isinstance(scheduler, DaskSession) else DaskSession(scheduler, workers)
    return _stream(batches, model, session, deadline, max_seconds)


def _stream(batches, model, session, deadline, max_seconds):
    from distributed import KilledWorker

    from brickwork.pipeline import _too_slow
    from brickwork.typology import unit_id

    client = session.client
    futures = collections.deque()
    try:
        payload = session._cloudpickle.dumps((model.design, model.surface))
        digest = hashlib.sha256(payload).hexdigest()
        shared = client.scatter(payload, broadcast=True, hash=False)
        total = sum(len(b[1]) for b in batches)
        done = 0
        ahead = 4 * session.threads      # tasks in flight: every worker busy, memory flat
        todo = iter(batches)

        def submit(b):
            fut = client.submit(_run_tile, shared, digest, list(b[1]), pure=False)
            futures.append((fut, b))

        for b in itertools.islice(todo, ahead):
            submit(b)
        while futures:
            fut, (units_dir, tile) = futures.popleft()
            for b in itertools.islice(todo, 1):
                submit(b)
            wait = None if deadline is None else max(0.0, deadline - time.perf_counter())
            try:
                lines, files = fut.result(timeout=wait)
            except TimeoutError:
                raise _too_slow(max_seconds, done, total) from None
            except KilledWorker:
                first, last = unit_id(*tile[0]), unit_id(*tile[-1])
                raise GeometryError(None, f"Dask workers died (killed, or out of memory) building units "
                                          f"{first}..{last}; nothing was written") from None
            except OSError as exc:
                if isinstance(exc, OutputError):
                    raise
                raise OutputError(f"lost the Dask scheduler at {session.scheduler} ({exc}); nothing was "
                                  "written") from None
            for name, data in files:
                try:
                    (Path(units_dir) / name).write_bytes(data)
                except OSError as exc:
                    raise OutputError(f"cannot write {Path(units_dir) / name}: {exc.strerror or exc}") from None
            done += len(lines)
            yield lines
    finally:
        for fut, _ in futures:
            fut.cancel()
        session.close()
