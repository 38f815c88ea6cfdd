"""Reading a written output folder back, for the writers that run after the units.

The designer's files (``model.3dm``, ``preview.glb``, ``assembly.html``) are made
from what the folder holds - ``manifest.json`` and ``units/*.stl`` - so that
``brickwork guide OUT`` can rewrite them for a folder built earlier, and every
file shows exactly the units that were written. Each file is written under a
temporary name next to its final one and moved into place with ``os.replace``:
a reader never sees half a file.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

from brickwork.errors import OutputError
from brickwork.export.manifest import read_manifest
from brickwork.export.stl import read_stl


def unit_entries(manifest: dict) -> list[dict]:
    """The manifest's units in placement order (``order``), checked to be 0..n-1."""
    units = sorted(manifest["units"], key=lambda e: e["order"])
    orders = [e["order"] for e in units]
    if orders != list(range(len(units))):
        raise OutputError("manifest.json: unit placement orders are not 0..n-1")
    return units


def plate_of(entry: dict):
    """The plate a manifest unit is on (its ``print.plate``, or a top-level ``plate``), None if not recorded."""
    plate = entry.get("plate")
    if plate is None:
        plate = (entry.get("print") or {}).get("plate")
    return plate


def iter_unit_meshes(out, units):
    """Yield ``(entry, V (n, 3) float64, F (m, 3) int64)`` for each entry, one STL at a time.

    ``V`` holds the STL's distinct float32 positions (length unit of the manifest).
    """
    out = Path(out)
    for e in units:
        V, F = read_unit_mesh(out / e["file"])
        yield e, V, F


# meshes kept by `keeping_unit_meshes`: {path: (V, F)}, and the bytes left to keep more
_KEPT: dict | None = None
_ROOM = [0]
KEEP_BYTES = 32 << 20      # about 1500 units of a few hundred vertices (more are read again)


@contextmanager
def keeping_unit_meshes(max_bytes: int = KEEP_BYTES):
    """Within the block, :func:`read_unit_mesh` keeps the meshes it reads (``max_bytes`` of
    arrays at most; past that it reads as before), so that the writers that run one after
    the other read and merge each STL once instead of once each. The arrays handed out are
    read-only. Worker processes forked inside the block inherit what was kept before the fork.
    """
    global _KEPT
    outer, room = _KEPT, _ROOM[0]
    _KEPT, _ROOM[0] = {}, int(max_bytes)
    try:
        yield
    finally:
        _KEPT, _ROOM[0] = outer, room


def read_unit_mesh(path) -> tuple:
    """``read_stl(path)``, or the mesh kept from an earlier read (see :func:`keeping_unit_meshes`)."""
    if _KEPT is None:
        return read_stl(path)
    key = os.path.abspath(path)
    mesh = _KEPT.get(key)
    if mesh is None:
        mesh = read_stl(path)
        size = mesh[0].nbytes + mesh[1].nbytes
        if size <= _ROOM[0]:
            for a in mesh:
                a.flags.writeable = False
            _KEPT[key] = mesh
            _ROOM[0] -= size
    return mesh


def design_of(manifest: dict, design=None):
    """The design as the manifest records it (``design`` is ignored: see :func:`model_of`)."""
    from brickwork.design import design_from_dict

    return design_from_dict(manifest["design"])


def model_of(manifest: dict, model=None):
    """The :class:`~brickwork.model.Model` of the design the manifest records.

    The manifest holds the design rounded to 9 significant digits, which can
    differ from the build's in-memory design in the last digits (an inch design
    converted to mm). Every writer works from the recorded design so that
    ``brickwork guide OUT`` rewrites the very bytes the build wrote; the build's
    ``model`` is reused when its design is exactly the recorded one.

    Raises :class:`~brickwork.errors.DesignError` when the recorded design cannot be
    rebuilt (e.g. its Rhino file has gone).
    """
    from brickwork.model import Model

    design = design_of(manifest)
    if model is not None and model.design == design:
        return model
    return Model(design)


def load(out) -> dict:
    """``OUT/manifest.json``, read (OutputError when missing or not a manifest)."""
    return read_manifest(Path(out) / "manifest.json")


@contextmanager
def replacing(path):
    """Write to a temporary name beside ``path``; ``os.replace`` it into place on success.

    Yields the temporary path. On an exception the temporary file is removed and
    ``path`` is left as it was.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


__all__ = ["unit_entries", "plate_of", "iter_unit_meshes", "keeping_unit_meshes", "read_unit_mesh", "design_of", "model_of", "load", "replacing"]
