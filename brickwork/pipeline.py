"""design -> surface -> grid -> units -> files, in parallel worker processes, atomically.

The build writes into a temporary folder next to the output folder and swaps
it into place only when every unit is built and written, so a failed or
killed build leaves an existing output untouched. A stale temporary folder of
a build that died is removed by the next build of the same output.
"""

from __future__ import annotations

import collections
import itertools
import json
import multiprocessing as mp
import os
import shutil
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from .errors import DesignError, OutputError
from .lengths import factor
from .typology import TYPOLOGIES, typology, unit_id

# tasks are tiles of cells: neighbours share joint geometry within a task, so larger tiles
# compute fewer joints twice (1/8 of them at 8 x 8 instead of 1/4 at 4 x 4); small grids
# keep 4 x 4 tiles so that every worker gets some
TILE, TILE_LARGE, LARGE_GRID = 4, 8, 1024


def _tile_size(rows: int, columns: int) -> int:
    return TILE_LARGE if rows * columns >= LARGE_GRID else TILE


def _tiles(rows: int, columns: int):
    """Cells in square tiles (row-major inside each tile), tiles in row-major order."""
    n = _tile_size(rows, columns)
    for r0 in range(0, rows, n):
        for c0 in range(0, columns, n):
            yield [(r, c) for r in range(r0, min(r0 + n, rows)) for c in range(c0, min(c0 + n, columns))]


class _Batches:
    """The tasks of a build, ``(units_dir, tile)`` in order, made as they are taken (a list of
    every tile holds every cell: memory that grows with the grid); iterable more than once."""

    def __init__(self, units_dir: str, rows: int, columns: int):
        self.units_dir, self.rows, self.columns = units_dir, rows, columns

    def __iter__(self):
        return ((self.units_dir, tile) for tile in _tiles(self.rows, self.columns))

    def __len__(self) -> int:
        n = _tile_size(self.rows, self.columns)
        return -(-self.rows // n) * -(-self.columns // n)


@dataclass(frozen=True)
class BuildReport:
    units: int
    typology_counts: dict
    volume: float          # mm^3
    seconds: float
    out_dir: Path
    notes: list = field(default_factory=list)
    grid: tuple | None = None   # (rows, columns) built, which [grid] fit = "bed" may have chosen


_MODEL = None  # the model of the running build, inherited by forked workers


def _build_batch(task):
    """Worker: build and write a batch of units; returns their manifest entries."""
    from .export.stl import write_stl
    from .unit.builder import build_unit, unit_joints
    from .unit.connectors import joints

    units_dir, cells = task
    units_dir = Path(units_dir)
    # per-process caches (joints, insertion directions) serve one tile; dropping
    # them keeps a worker's memory flat however many units it builds
    _MODEL.drop_caches()
    # every joint the tile needs, computed together (brickwork.unit.connectors.joints)
    joints(_MODEL, list(dict.fromkeys(k for rc in cells for k in unit_joints(_MODEL, *rc))))
    from .export.manifest import dumps_unit

    k3 = factor(_MODEL.design.output_units) ** 3
    out = []
    for row, col in cells:
        u = build_unit(_MODEL, row, col)
        write_stl(units_dir / f"{u.id}.stl", u.vertices, u.faces)
        e = manifest_entry(_MODEL, k3, {
            "id": u.id, "row": row, "column": col, "typology": u.typology,
            "volume": u.volume, "bbox": [list(u.bbox[0]), list(u.bbox[1])],
            "insertion_direction": list(u.insertion_direction),
            "tabs": [{"side": s, "into": i} for s, i in u.tabs],
            "removed": dict(u.removed), "tab_volume": u.tab_volume, "labelled": u.labelled,
        })
        # the manifest text is rendered here, in the worker; the build keeps the figures
        out.append(UnitLine(e["order"], dumps_unit(e), e["typology"], e["volume"], e["removed"]["void"],
                            e["removed"]["label"], e["removed"]["notch"] - e["tab_volume"], u.cell_volume))
    return out


@dataclass(frozen=True)
class UnitLine:
    """A built unit as the build needs it: its manifest text and the figures it adds up."""

    order: int
    text: str                 # dumps_unit() of the manifest entry
    typology: str
    volume: float
    void: float
    label: float
    notch_clearance: float    # notch material removed beyond the tab that fills it
    cell_volume: float = 0.0  # mm^3 of the unit's nominal cell (summed into the shell volume)


def manifest_entry(model, k3: float, e: dict) -> dict:
    """A worker's raw unit record -> its manifest entry (volumes in output units^3)."""
    g = model.grid
    r, c = e["row"], e["column"]
    removed = e.pop("removed")
    tab = e.pop("tab_volume") / k3
    e["removed"] = {"void": removed["void"] / k3, "label": removed["label"] / k3,
                    "notch": removed["notch_clearance"] / k3}
    e["removed"]["notch_clearance"] = e["removed"]["notch"]
    e["tab_volume"] = tab
    e.update(file=f"units/{e['id']}.stl", neighbours=_neighbours(model, r, c), order=model.order(r, c))
    assert e["typology"] == typology(r, c, g.rows, g.columns, g.closed_u)
    return e


def _validate(model):
    """Checks that need the model (surface and grid) before any unit is built."""
    from .surfaces import max_offset_thickness
    from .unit.connectors import connector_sizes

    limit = max_offset_thickness(model.surface, model.sign)
    if model.thickness >= 0.9 * limit:
        d = model.design
        f = factor(d.units)
        raise DesignError(
            "unit.thickness",
            f"{model.thickness / f:g} {d.units} is too thick for this surface: its tightest curvature "
            f"radius toward the offset side is {limit / f:.4g} {d.units}, and the offset would fold onto "
            f"itself; use a thickness below {0.9 * limit / f:.4g} {d.units} or set unit.flip",
        )
    _check_tolerance(model)
    connector_sizes(model)
    _check_creases(model)


MIN_TOLERANCE_MM = 0.01


def _check_tolerance(model):
    """A clearance below printer and float32 STL precision cannot be made or verified."""
    d = model.design
    tol = d.connectors.tolerance
    reach = model.reach / factor(d.output_units)
    ulp = float(np.spacing(np.float32(reach))) * factor(d.output_units)
    least = max(MIN_TOLERANCE_MM, 50.0 * ulp)
    if tol < least:
        f = factor(d.units)
        raise DesignError(
            "connectors.tolerance",
            f"{tol / f:g} {d.units} is too small: a tab needs a clearance of at least {least / f:.4g} "
            f"{d.units} ({least:.3g} mm) to be printed and verified in float32 STL files of this size",
        )


def _check_creases(model, degrees: float = 0.5):
    """Tabs cannot cross a crease: refuse folds of the surface where tabs lie.

    Around every joint, over the stretch its tab and notch occupy (the middle
    span of the edge and twice the tab's reach across it), unit normals are
    compared step by step along and across the joint; a fold shows as one step
    turning by the fold's angle, far more than the steps beside it.
    """
    from .unit.connectors import connector_sizes
    from .unit.shell import kinked

    g = model.grid
    surf = model.surface
    seam_only = not surf.may_fold      # smooth by construction: only a ring's seam can crease
    d = model.design
    p, root = connector_sizes(model)
    reach = 2.0 * (p + root + d.connectors.tolerance)
    cos_limit = np.cos(np.radians(degrees))
    half = 0.5 * min(1.0, d.connectors.span + 0.2)
    across = np.linspace(-1.0, 1.0, 33)
    along = np.linspace(-1.0, 1.0, 33)

    def folds(joint_u: bool, centre: float, lo: float, hi: float) -> bool:
        mid, w = 0.5 * (lo + hi), half * (hi - lo)
        a = mid + w * along
        ca, cb = (np.full_like(a, centre), a) if joint_u else (a, np.full_like(a, centre))
        gu, gv = model.shell.gradient_norms(ca, cb, 0.0)
        width = reach * float(np.nanmax(gu if joint_u else gv))
        b = centre + width * across
        if not joint_u:
            b = np.clip(b, 0.0, 1.0)
        A, Bb = np.meshgrid(a, b, indexing="ij")
        n = surf.normal(Bb, A) if joint_u else surf.normal(A, Bb)
        if kinked(n, 1, cos_limit) or kinked(n, 0, cos_limit):
            return True
        # a corner in the plane of the surface (a polyline bent within the wall) does
        # not turn the normals but does bend the edge a tab runs along
        x = surf.evaluate(Bb, A) if joint_u else surf.evaluate(A, Bb)
        tangent = np.diff(x, axis=0)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=-1, keepdims=True), 1e-300)
        return kinked(tangent, 0, cos_limit)

    def joints():
        """(key, joint_u, centre, lo, hi, where) of every joint, one at a time (a list of them
        all, with their messages, was 25 MiB at 50,000 units)."""
        seam = [0] if g.closed_u else []
        for r in range(g.rows):
            for k in (seam if seam_only else list(range(1, g.columns)) + seam):
                yield ("grid.columns", True, float(g.u[k]), float(g.v[r]), float(g.v[r + 1]),
                       lambda k=k, r=r: f"between columns {k or g.columns} and {k + 1} of row {r + 1}")
        if seam_only:
            return
        for k in range(1, g.rows):
            for c in range(g.columns):
                yield ("grid.rows", False, float(g.v[k]), float(g.u[c]), float(g.u[c + 1]),
                       lambda k=k, c=c: f"between rows {k} and {k + 1} of column {c + 1}")

    for key, joint_u, centre, lo, hi, where in joints():
        if folds(joint_u, centre, lo, hi):
            raise DesignError(
                key,
                f"the surface folds or bends sharply (a crease, or a polyline corner) where the tab {where()} would lie; "
                "tabs cannot cross a corner: choose a grid whose tabs stay clear of the corners, or a "
                "smooth curve or surface (degree 3)",
            )


# --- worker pool and time limit (issue 4) ----------------------------------------------
DEFAULT_MAX_SECONDS = 3600.0
# Optimistic rates (units per second per core): a job estimated slower than the limit even
# at these rates is refused before anything is written; bench/README measures about half.
BEST_BUILD_RATE = 250.0
BEST_CHECK_RATE = 100.0


def estimate_seconds(units: int, workers: int | None, verify: bool) -> float:
    """The least time (s) a build of ``units`` can take (see BEST_BUILD_RATE)."""
    n = max(1, workers or os.cpu_count() or 1)
    return units / (BEST_BUILD_RATE * n) + (units / BEST_CHECK_RATE if verify else 0.0)


def _refuse_too_long(units: int, workers, verify: bool, max_seconds) -> None:
    from .errors import LimitError

    if not max_seconds:
        return
    est = estimate_seconds(units, workers, verify)
    if est > max_seconds:
        raise LimitError("max_seconds",
                         f"{units} units would take at least {est:.2g} s on {max(1, workers or os.cpu_count() or 1)} "
                         f"worker(s), more than the limit of {max_seconds:g} s; raise it with --max-seconds")


def _too_slow(max_seconds, done: int, total: int):
    from .errors import LimitError

    return LimitError("max_seconds",
                      f"the build ran longer than the limit of {max_seconds:g} s ({done} of {total} units "
                      "built) and was stopped; nothing was written; raise the limit with --max-seconds")


def _init_worker():
    """Pool initializer: put the worker on a CPU of its own (:func:`brickwork.cpus.pin_worker`:
    manifold3d's threads gain nothing on units this small, and N workers on N cores would
    fight over them) and let it die with the build (Linux: a worker of a build killed by
    SIGKILL gets SIGKILL too, instead of idling on)."""
    from .cpus import pin_worker

    pin_worker()
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)      # PR_SET_PDEATHSIG
        if os.getppid() == 1:                       # the build died before prctl took effect
            os._exit(1)
    except (OSError, AttributeError):               # not Linux: nothing to do
        pass


def _results(batches, workers: int, deadline, max_seconds):
    """Worker results of ``batches`` in order (a generator; ``close()`` stops the workers).

    A ``concurrent.futures.ProcessPoolExecutor`` (fork, workers pinned by
    ``_init_worker``): a worker that dies (SIGKILL, out of memory) breaks the pool
    and fails the build with GeometryError naming the units in progress, where a
    ``multiprocessing.Pool`` would wait forever. A worker's own exception (a
    GeometryError naming its unit) is raised as it is. Past ``deadline``
    (perf_counter time) the build stops with LimitError.
    """
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool

    from .errors import GeometryError

    total = sum(len(b[1]) for b in batches)
    done = 0
    if workers == 1:
        for batch in batches:
            if deadline is not None and time.perf_counter() > deadline:
                raise _too_slow(max_seconds, done, total)
            res = _build_batch(batch)
            done += len(res)
            yield res
        return
    ctx = mp.get_context("fork")     # safe: the building process is on one CPU (brickwork.cpus)
    ex = cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker)
    futures = collections.deque()
    finished = False
    ahead = 4 * workers      # tasks in flight: enough to keep every worker busy; results are
    todo = iter(batches)     # released as they are taken, so memory does not grow with the grid
    try:
        for b in itertools.islice(todo, ahead):
            futures.append((ex.submit(_build_batch, b), b[1]))
        while futures:
            fut, tile = futures.popleft()
            for b in itertools.islice(todo, 1):
                futures.append((ex.submit(_build_batch, b), b[1]))
            wait = None if deadline is None else max(0.0, deadline - time.perf_counter())
            try:
                res = fut.result(timeout=wait)
            except cf.TimeoutError:
                raise _too_slow(max_seconds, done, total) from None
            except BrokenProcessPool:
                first, last = unit_id(*tile[0]), unit_id(*tile[-1])
                raise GeometryError(None, f"a worker process died (killed, or out of memory) while building "
                                          f"units {first}..{last} or others in progress; nothing was written") from None
            done += len(res)
            yield res
        finished = True
    finally:
        if not finished:
            for fut, _ in futures:
                fut.cancel()
            for proc in list((getattr(ex, "_processes", None) or {}).values()):   # stop tiles in progress now
                proc.terminate()
        ex.shutdown(wait=True, cancel_futures=True)
# --- end worker pool and time limit -----------------------------------------------------


# --- verify before the swap (issue 4) -----------------------------------------------
def _verify(tmp: Path, progress: bool, workers: int = 1) -> None:
    """``brickwork check`` on the finished temporary folder (on ``workers`` processes, issue 3);
    writes ``check.json`` there."""
    from .errors import CheckError
    from .verify.check import run_check, write_report

    report = run_check(tmp, progress=progress, workers=workers)
    write_report(tmp, report)
    if not report.ok:
        shown = "; ".join(report.failures[:3]) + ("; ..." if len(report.failures) > 3 else "")
        raise CheckError(f"the built units failed their check ({len(report.failures)} problem(s)): {shown}; "
                         "the previous output is untouched (--no-verify writes the units unchecked)")
# --- end verify ------------------------------------------------------------------------


def _clean_stale(out_dir: Path):
    """Remove temporary folders of earlier builds of out_dir whose process is gone."""
    for p in out_dir.parent.glob(f".brickwork-tmp-{out_dir.name}-*"):
        try:
            pid = int(p.name.rsplit("-", 2)[-2])
        except (ValueError, IndexError):
            continue
        alive = True
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            alive = False
        except PermissionError:
            pass
        if not alive or pid == os.getpid():
            shutil.rmtree(p, ignore_errors=True)


def _prepare(out_dir: Path) -> Path:
    out_dir = Path(out_dir).absolute()
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"output path {out_dir} is a file, not a folder; choose another -o")
    for parent in out_dir.parents:      # issue 4: name the file that is in the way
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"cannot write the output folder {out_dir}: {parent} is a file, not a folder")
            break
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        _clean_stale(out_dir)
        tmp = out_dir.parent / f".brickwork-tmp-{out_dir.name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        (tmp / "units").mkdir(parents=True)
    except OSError as e:
        raise OutputError(f"cannot write the output folder {out_dir}: {e.strerror or e}") from None
    return tmp


def _swap(tmp: Path, out_dir: Path):
    out_dir = Path(out_dir).absolute()
    old = None
    if out_dir.exists():
        old = out_dir.parent / f".brickwork-tmp-{out_dir.name}-{os.getpid()}-old{uuid.uuid4().hex[:6]}"
        os.replace(out_dir, old)
    os.replace(tmp, out_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _neighbours(model, row, col):
    out = {}
    for side in ("left", "right", "below", "above"):
        nb = model.neighbour(row, col, side)
        out[side] = unit_id(*nb) if nb is not None and nb != (row, col) else None
    return out


def build(design, out_dir, workers: int | None = None, progress: bool = False,
          skip: frozenset = frozenset(), verify: bool = False,
          max_seconds: float | None = None, scheduler=None) -> BuildReport:
    """Build every unit of ``design`` into ``out_dir`` (see module docstring), the calling
    process kept on one CPU meanwhile (:func:`brickwork.cpus.single_cpu`: the workers it
    forks must not inherit a thread pool; each of them gets a CPU of its own).

    ``scheduler`` (issue 5): ``"tcp://HOST:PORT"`` runs the tiles of units on that Dask
    cluster, ``"local"`` on a ``LocalCluster`` of ``workers`` processes
    (``brickwork.scale.dask``); None: local worker processes.

    ``skip`` names deliverables (``brickwork.deliverables.WRITERS``) not to write.
    ``verify``: run ``brickwork check`` on the temporary folder before the swap and
    keep its report as ``check.json``; a failed check raises CheckError (exit 1)
    and leaves an existing output untouched.
    ``max_seconds`` (None: ``DEFAULT_MAX_SECONDS``; 0: no limit): a build that
    :func:`estimate_seconds` says cannot finish in time is refused before anything is
    written, and one that runs longer is stopped (LimitError, exit 2; with one worker
    the time is checked between tiles of units).
    """
    from .cpus import single_cpu

    with single_cpu():
        return _build(design, out_dir, workers, progress, skip, verify, max_seconds, scheduler)


def _build(design, out_dir, workers, progress, skip, verify, max_seconds, scheduler) -> BuildReport:
    if max_seconds is None:
        max_seconds = DEFAULT_MAX_SECONDS
    global _MODEL
    from .design import design_to_dict
    from .export.manifest import write_manifest_streamed
    from .model import Model

    start = time.perf_counter()
    # bed fit (brickwork.job.bedfit): [grid] fit = "bed" chooses rows x columns; cells that
    # cannot fit the printer's bed in any orientation are refused before anything is built
    from .job.bedfit import refuse_oversized, resolve_grid

    design, surface = resolve_grid(design)
    model = Model(design, surface)
    _validate(model)
    refuse_oversized(model)
    notes = list(design.notes)
    src = getattr(model.surface, "source_unit", None)
    if src is not None and src != design.units:
        notes.append(f"the Rhino file's unit system ({src}) was used for the surface, not units = "
                     f"{design.units!r}")
    notes += model.__dict__.get("_notes", [])
    _return_freed_memory()
    g = model.grid
    units = g.rows * g.columns
    # --- Dask cluster (issue 5): connected before anything is written ---
    session = None
    if scheduler is not None:
        from .scale.dask import DaskSession

        session = DaskSession(scheduler, workers)
    try:
        _refuse_too_long(units, session.threads if session else workers, verify, max_seconds)
        tmp = _prepare(Path(out_dir))
    except BaseException:
        if session is not None:
            session.close()
        raise
    # --- end Dask cluster ---
    try:
        batches = _Batches(str(tmp / "units"), g.rows, g.columns)
        workers = workers or os.cpu_count() or 1
        local_workers = workers     # the check and the deliverables' work (issue 3), not capped by tiles
        workers = max(1, min(workers, len(batches)))
        _MODEL = model
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=units, unit="unit", desc="building", leave=False)
        acc = _Totals(model, design)
        lines = tmp / ".units.jsonl"   # manifest entries, streamed to disk in placement order
        try:
            # --- worker pool (issue 4): a dead worker or the time limit stops the build ---
            deadline = start + max_seconds if max_seconds else None
            if session is not None:     # issue 5: the generator owns the session and closes it
                from .scale.dask import results_on_dask

                results = results_on_dask(batches, model, session, deadline, max_seconds)
            else:
                results = _results(batches, workers, deadline, max_seconds)
            # --- end worker pool ---
            # Tiles finish in order, but a row of units is complete only when the last tile of
            # its band of rows is: the entries that wait for their turn are parked in a spill file
            # (their texts held in memory were a band of rows of the wall, 2 MiB at 50,000 units)
            # and only where each one lies is kept, until its band is written.
            pending = {}                # order -> (offset, size) in the spill file
            with open(lines, "wb") as fh, open(tmp / ".units.waiting", "w+b") as spill:
                for res in results:
                    for e in res:
                        e = acc.add(e)
                        line = (json.dumps(e.text) + "\n").encode("utf-8")
                        pending[e.order] = (spill.seek(0, os.SEEK_END), len(line))
                        spill.write(line)
                    while acc.written in pending:
                        offset, size = pending.pop(acc.written)
                        spill.seek(offset)
                        fh.write(spill.read(size))
                        acc.written += 1
                    if not pending:     # a band written: its spill is not needed any more
                        spill.seek(0)
                        spill.truncate()
                    if bar is not None:
                        bar.update(len(res))
            (tmp / ".units.waiting").unlink()
            if pending or acc.written != units:
                raise RuntimeError("internal error: units missing from the build")
        finally:
            results.close()             # stops the workers (issue 4)
            if bar is not None:
                bar.close()
            _MODEL = None

        def unit_texts():
            with open(lines, encoding="utf-8") as fh:
                for line in fh:
                    yield json.loads(line)

        from .deliverables import write_deliverables, written

        header = acc.header(design_to_dict(design))
        header["deliverables"] = written(frozenset(skip))   # issue 3: which files check must find
        write_manifest_streamed(tmp / "manifest.json", header, unit_texts())
        lines.unlink()

        write_deliverables(tmp, model, design, frozenset(skip), workers=local_workers)
        # --- verify before the swap (issue 4) ---------------------------------------
        if verify:
            _verify(tmp, progress, local_workers)
        # --- end verify -------------------------------------------------------------
        _swap(tmp, Path(out_dir))
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if session is not None:         # issue 5: closing twice is harmless
            session.close()
        raise
    counts = {t: n for t, n in acc.counts.items() if n}
    volume_mm3 = acc.totals["volume"] * factor(design.output_units) ** 3
    return BuildReport(acc.written, counts, volume_mm3, time.perf_counter() - start, Path(out_dir), notes,
                       grid=(g.rows, g.columns))


def _return_freed_memory() -> None:
    """Give the heap's free pages back to the system before the workers are forked.

    The model's preparation (the surface's splines, the grid's measured refinement, the
    pre-build checks) allocates and frees temporaries that grow with the design; glibc keeps
    the freed pages mapped (about 12 MiB at 50,000 units of the bench wall, 3 at 1,000),
    and every forked worker would map them too: the build's resident memory would grow
    with the grid for data nobody holds. ``malloc_trim(0)`` returns them; a no-op where the
    C library has no such call (macOS, musl)."""
    try:
        import ctypes

        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass


class _Totals:
    """Keeps the running totals of the units built (and the header of the manifest)."""

    def __init__(self, model, design):
        self.model = model
        self.k3 = factor(design.output_units) ** 3
        self.written = 0
        self.counts = {t: 0 for t in TYPOLOGIES}
        g = model.grid
        # the nominal cells' volumes come with the units (the workers have the cells at hand)
        # and are summed in placement order, as they always were
        self.cells = np.zeros(g.rows * g.columns)
        self.totals = {"units": 0, "volume": 0.0, "shell_volume": 0.0, "removed_void": 0.0,
                       "removed_label": 0.0, "notch_clearance": 0.0}

    def add(self, e: UnitLine) -> UnitLine:
        t = self.totals
        t["units"] += 1
        t["volume"] += e.volume
        t["removed_void"] += e.void
        t["removed_label"] += e.label
        # notch material removed beyond the tab that fills it: clearances and insertion paths
        t["notch_clearance"] += e.notch_clearance
        self.counts[e.typology] += 1
        self.cells[e.order] = e.cell_volume
        return e

    def header(self, design_dict: dict) -> dict:
        from .unit.connectors import connector_sizes

        model, g = self.model, self.model.grid
        self.totals["shell_volume"] = sum(self.cells.tolist()) / self.k3
        p, root = connector_sizes(model)
        ring = None
        if g.closed_u:
            ring = ("each row closes with its last unit: its right tab slides down into a groove that is "
                    "open at the top of the row's first unit")
        return {
            "brickwork_version": __version__,
            "length_unit": model.design.output_units,
            "design": design_dict,
            "grid": {"rows": g.rows, "columns": g.columns, "closed_u": bool(g.closed_u),
                     "u": [float(x) for x in g.u], "v": [float(x) for x in g.v]},
            "connectors": {"protrusion_mm": p, "root_mm": root,
                           "tolerance_mm": model.design.connectors.tolerance},
            "assembly": {"order": "bottom row first, left to right", "ring_closure": ring},
            "totals": self.totals,
        }
