"""Files written after the units: the print job and the designer's files.

``write_deliverables(out, model, design, progress)`` is called by
``brickwork.pipeline.build`` inside the build's temporary folder, after
``units/*.stl`` and ``manifest.json`` are written and before the folder is
moved into place, so a failure here leaves no partial output either. Each
writer reads what it needs from the folder (``manifest.json`` and the STLs)
and from the in-memory ``model``; writers that also serve ``brickwork reprint``
must work from the folder alone.

Writers run in the order of ``WRITERS``; each one is ``fn(out, model, design)``
and may rewrite ``manifest.json`` (e.g. to record plates) with
``brickwork.export.manifest`` helpers.

With several workers and both "plates" and "rhino" to write, the two longest
parts - the plate files and ``model.3dm`` - run side by side instead: the plates
are oriented and packed and recorded in ``manifest.json`` first
(:func:`brickwork.job.plates.plan_plates`), then one pool of forked workers
writes the plate files and the runs of units of ``model.3dm``
(:func:`brickwork.export.rhino.plan_3dm`) while this process writes the other
files, which read the manifest as the plates left it. The bytes are those of the
writers run one after the other.
"""

from __future__ import annotations

from pathlib import Path

# (name, "module:function") - imported lazily so `brickwork --help` stays quick
WRITERS: list[tuple[str, str]] = [
    # print orientation, plates/plate-NN.3mf and each unit's plate in manifest.json
    ("plates", "brickwork.job.plates:write_plates"),
    # the designer's files read manifest.json as it stands: keep them after any
    # writer that records plates in it
    ("rhino", "brickwork.export.rhino:write_3dm"),
    ("glb", "brickwork.export.glb:write_glb"),
    ("guide", "brickwork.guide:write_guide"),
]


# writers that share their per-unit or per-plate work out over worker processes
# (``workers=`` keyword; the same bytes for any number)
PARALLEL_WRITERS = frozenset({"plates", "rhino"})


def written(skip: frozenset = frozenset()) -> list[str]:
    """The names of the writers a build with ``skip`` runs, in order (recorded in the manifest
    as ``deliverables``, so that ``brickwork check`` knows which files must be there)."""
    return [name for name, _ in WRITERS if name not in skip]


def write_deliverables(out: Path, model, design, skip: frozenset = frozenset(), workers: int = 1) -> list[str]:
    """Run every writer not named in ``skip``; returns the names written."""
    from brickwork.export import folder

    done = []
    with folder.keeping_unit_meshes():    # each writer reads every unit's STL: read and merge it once
        if workers > 1 and PARALLEL_WRITERS - skip:
            # read here, before the writers fork their workers, which then inherit the meshes
            for e in folder.load(out)["units"]:
                folder.read_unit_mesh(Path(out) / e["file"])
        if workers > 1 and not PARALLEL_WRITERS & skip:
            return _side_by_side(Path(out), model, design, skip, workers)
        for name, target in WRITERS:
            if name in skip:
                continue
            extra = {"workers": workers} if name in PARALLEL_WRITERS and workers > 1 else {}
            _run_writer(target, Path(out), model, design, **extra)
            done.append(name)
    return done


def _run_writer(target: str, out: Path, model, design, **extra) -> None:
    """Call the writer ``target`` ("module:function" of ``WRITERS``)."""
    import importlib

    module, fn = target.split(":")
    getattr(importlib.import_module(module), fn)(out, model, design, **extra)


def _side_by_side(out: Path, model, design, skip: frozenset, workers: int) -> list[str]:
    """The writers with the plate files and ``model.3dm`` on one pool of ``workers`` forked
    processes, the other writers meanwhile in this one (see the module docstring)."""
    from brickwork.export import rhino
    from brickwork.job import plates

    _, plate_jobs = plates.plan_plates(out, model, design, workers=workers)
    plan = rhino.plan_3dm(out, model, design, workers)
    try:
        _files_side_by_side(out, model, design, skip, plate_jobs, plan, workers)
    finally:
        plan.discard()
    return written(skip)


def _files_side_by_side(out: Path, model, design, skip, plate_jobs, plan, workers: int) -> None:
    """The plate files and the parts of ``model.3dm`` on the pool, the other writers here meanwhile,
    then ``model.3dm`` joined."""
    from brickwork.job.pool import fork_start, run_job

    # the longest first (a unit costs about twice as much in model.3dm as on a plate)
    jobs = sorted([(n, job) for n, job in plate_jobs] + [(2.2 * n, job) for n, job in plan.jobs],
                  key=lambda j: -j[0])
    wait = fork_start(run_job, [job for _, job in jobs], workers, chunks_per_worker=len(jobs))
    try:
        for name, target in WRITERS:
            if name in skip or name in PARALLEL_WRITERS:
                continue
            _run_writer(target, out, model, design)
    finally:
        wait()
    plan.finish()
