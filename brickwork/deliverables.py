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
    import importlib

    from brickwork.export import folder

    done = []
    with folder.keeping_unit_meshes():    # each writer reads every unit's STL: read and merge it once
        if workers > 1 and PARALLEL_WRITERS - skip:
            # read here, before the writers fork their workers, which then inherit the meshes
            for e in folder.load(out)["units"]:
                folder.read_unit_mesh(Path(out) / e["file"])
        for name, target in WRITERS:
            if name in skip:
                continue
            module, fn = target.split(":")
            extra = {"workers": workers} if name in PARALLEL_WRITERS and workers > 1 else {}
            getattr(importlib.import_module(module), fn)(Path(out), model, design, **extra)
            done.append(name)
    return done
