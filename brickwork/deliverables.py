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


def write_deliverables(out: Path, model, design, skip: frozenset = frozenset()) -> list[str]:
    """Run every writer not named in ``skip``; returns the names written."""
    import importlib

    done = []
    for name, target in WRITERS:
        if name in skip:
            continue
        module, fn = target.split(":")
        getattr(importlib.import_module(module), fn)(Path(out), model, design)
        done.append(name)
    return done
