"""``OUT/model.3dm``: the design surface and every unit, for Rhino (rhino3dm).

Contents, in the design's length unit (``design.units``; the file's
``ModelUnitSystem`` says which):

* layer ``design surface``: the surface the units were cut from, one NURBS
  surface named ``design surface``. A ``surface`` form (inline NURBS or a Rhino
  file) and the flat ``rectangle`` and corner ``quad`` forms are written
  exactly; a Coons ``quad`` (edges) and ``two-curves`` are written as the
  degree-1 NURBS surface through the build's sample lattice (which follows
  ``unit.chord_tolerance``) with every step halved, which keeps it within the
  chord tolerance of the true surface (the tests measure it).
  Its user string ``representation`` says which.
* layers ``TLE TIB TRE MLE IB MRE BLE BIB BRE``, one per typology, each with its
  colour (:mod:`brickwork.export.colours`); every unit is a mesh named by its id
  on its typology's layer (colour by layer), with the STL's vertices (converted
  to the design's unit and stored in single precision, as rhino3dm writes
  meshes: within a float32 step of the exact value) and triangles, and user
  strings ``id``, ``row``, ``column`` (0-based, as in the
  manifest), ``typology``, ``order``, ``plate`` ("-" when the manifest records no
  plate) and ``insertion_direction`` ("dx, dy, dz").

The bytes are deterministic: object and layer ids are name-based UUIDs, and the
two things openNURBS stamps into every file - the path it was written to and the
time - are replaced by ``model.3dm`` and 2000-01-01 00:00 (see
:func:`_normalise`). Memory: rhino3dm holds the whole model before it writes, so
this writer needs about the size of all unit meshes at once (the others stream);
with several workers each holds its share of the units and writes it, and the
shares are joined into one file (the same bytes as one worker writes).
"""

from __future__ import annotations

import functools
import struct
import sys
import uuid
import zlib
from collections import deque
from pathlib import Path

import numpy as np

from brickwork.export import folder
from brickwork.export.colours import SURFACE_COLOUR, TYPOLOGY_COLOURS
from brickwork.lengths import factor

FILE_NAME = "model.3dm"
SURFACE_LAYER = "design surface"
ARCHIVE_VERSION = 7            # openNURBS 7 archives open in Rhino 7 and 8
RHINO_UNITS = {"mm": "Millimeters", "cm": "Centimeters", "m": "Meters", "in": "Inches"}
_NAMESPACE = uuid.UUID("5c1b7a0e-6f0d-4a53-9d35-6b7269636b77")  # fixed: ids depend on names only


def _uid(kind: str, name: str) -> uuid.UUID:
    return uuid.uuid5(_NAMESPACE, f"{kind}:{name}")


def write_3dm(out, model=None, design=None, workers: int = 1) -> Path:
    """Write ``OUT/model.3dm`` from ``OUT/manifest.json`` and ``OUT/units/*.stl``.

    ``model`` (the build's, or None to rebuild it from the manifest) supplies the
    design surface. With ``workers`` > 1 the units are shared out: each forked worker
    writes an archive of the layers and its run of units (the first also the
    surface), and their object records are joined into one file in unit order -
    the same bytes as one archive of everything, since openNURBS writes every
    object record on its own, from that object alone. Returns the path written.
    """
    from brickwork.job.pool import fork_map, run_job

    plan = plan_3dm(out, model, design, workers)
    try:
        fork_map(run_job, [job for _, job in plan.jobs], workers, chunks_per_worker=1)
        return plan.finish()
    finally:
        plan.discard()


class Plan3dm:
    """``model.3dm`` in parts: ``jobs`` (``(units, job)`` pairs; each ``job()`` writes the archive of
    one run of units, in any process), then ``finish()`` joins them into ``OUT/model.3dm`` and
    returns its path; ``discard()`` removes the parts (call it in any case)."""

    def __init__(self, out: Path, raws: list[Path], jobs: list):
        self.out, self.raws, self.jobs = out, raws, jobs

    def finish(self) -> Path:
        final = self.out / FILE_NAME
        with folder.replacing(final) as tmp:
            _normalise(self.raws[0], tmp, FILE_NAME, self.raws[1:])
        return final

    def discard(self) -> None:
        for raw in self.raws:
            raw.unlink(missing_ok=True)


def plan_3dm(out, model=None, design=None, parts: int = 1) -> Plan3dm:
    """The work of :func:`write_3dm` in ``parts`` runs of units (fewer for a small model)."""
    import rhino3dm  # noqa: F401  (here, so that forked workers inherit the module)

    out = Path(out)
    manifest = folder.load(out)
    design = folder.design_of(manifest, design)
    model = folder.model_of(manifest, model)
    units = folder.unit_entries(manifest)
    parts = max(1, min(int(parts or 1), len(units) // _MIN_UNITS_PER_PART))
    size, extra = divmod(len(units), parts)
    spans, start = [], 0
    for k in range(parts):
        spans.append((start, start + size + (1 if k < extra else 0)))
        start = spans[-1][1]
    raws = [out / f".{FILE_NAME}.raw{k}" for k in range(parts)]
    surface = design_surface(model, 1.0 / factor(design.units))   # here, once, before any fork

    def part(k: int) -> int:
        f = _archive(out, manifest, design, units[spans[k][0]:spans[k][1]], surface if k == 0 else None)
        if not f.Write(str(raws[k]), ARCHIVE_VERSION):
            raise OSError(f"rhino3dm could not write {raws[k]}")
        return k

    jobs = [(b - a, functools.partial(part, k)) for k, (a, b) in enumerate(spans)]
    return Plan3dm(out, raws, jobs)


_MIN_UNITS_PER_PART = 16    # fewer units per worker are not worth a process


def _archive(out: Path, manifest: dict, design, units: list[dict], surface=None):
    """A ``rhino3dm.File3dm`` with the layers, ``surface`` (the design surface and how it was made,
    from :func:`design_surface`; None for none) and ``units``."""
    import rhino3dm

    unit = design.units
    scale = factor(manifest["length_unit"]) / factor(unit)     # STL units -> file units

    f = rhino3dm.File3dm()
    f.Settings.ModelUnitSystem = getattr(rhino3dm.UnitSystem, RHINO_UNITS[unit])
    layers = {}
    for name, rgb in [(SURFACE_LAYER, SURFACE_COLOUR)] + list(TYPOLOGY_COLOURS.items()):
        layer = rhino3dm.Layer()
        layer.Name = name
        layer.Color = (*rgb, 255)
        layer.Id = _uid("layer", name)
        layers[name] = f.Layers.Add(layer)

    if surface is not None:
        nurbs, representation = surface
        attrs = rhino3dm.ObjectAttributes()
        attrs.Name = SURFACE_LAYER
        attrs.LayerIndex = layers[SURFACE_LAYER]
        attrs.Id = _uid("surface", SURFACE_LAYER)
        attrs.SetUserString("form", design.form.kind)
        attrs.SetUserString("representation", representation)
        f.Objects.AddSurface(nurbs, attrs)

    for e, V, F in folder.iter_unit_meshes(out, units):
        mesh = rhino3dm.Mesh()
        # one call per vertex and per face (rhino3dm has no bulk setter); map() spares the loop
        deque(map(mesh.Vertices.Add, *(V * scale).T.tolist()), 0)
        deque(map(mesh.Faces.AddFace, *F.T.tolist()), 0)
        attrs = rhino3dm.ObjectAttributes()
        attrs.Name = e["id"]
        attrs.LayerIndex = layers[e["typology"]]
        attrs.Id = _uid("unit", e["id"])
        for key, value in unit_strings(e).items():
            attrs.SetUserString(key, value)
        f.Objects.AddMesh(mesh, attrs)
    return f


def unit_strings(e: dict) -> dict[str, str]:
    """The user strings of a unit's mesh (all text)."""
    plate = folder.plate_of(e)
    return {
        "id": e["id"],
        "row": str(e["row"]),
        "column": str(e["column"]),
        "typology": e["typology"],
        "order": str(e["order"]),
        "plate": "-" if plate is None else str(plate),
        "insertion_direction": ", ".join(f"{float(c):.9g}" for c in e["insertion_direction"]),
    }


def design_surface(model, scale: float):
    """The design surface as a ``rhino3dm.NurbsSurface`` (coordinates x ``scale``) and how it was made."""
    import rhino3dm

    from brickwork.surfaces.base import Reoriented

    inner = model.surface
    while isinstance(inner, Reoriented):   # reorientation changes parameters, not the shape
        inner = inner.inner
    if _is(inner, "brickwork.surfaces.nurbs", "NurbsSurface"):
        return (_nurbs(rhino3dm, inner.degree_u, inner.degree_v, inner.points * scale, inner.weights,
                       inner.knots_u, inner.knots_v), "exact NURBS")
    if _is(inner, "brickwork.surfaces.rectangle", "RectangleSurface") or \
            _is(inner, "brickwork.surfaces.quad", "BilinearSurface"):
        s = model.surface
        corners = s.evaluate(np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[0.0, 1.0], [0.0, 1.0]]))
        knots = np.array([0.0, 0.0, 1.0, 1.0])
        return (_nurbs(rhino3dm, 1, 1, corners * scale, np.ones((2, 2)), knots, knots),
                "exact NURBS (bilinear)")
    g = model.grid
    lu, lv = _halved(np.asarray(g.lattice_u, float)), _halved(np.asarray(g.lattice_v, float))
    pts = model.surface.evaluate(lu[:, None], lv[None, :])
    if model.grid.closed_u:
        pts[-1] = pts[0]
    ku = np.concatenate([[lu[0]], lu, [lu[-1]]])
    kv = np.concatenate([[lv[0]], lv, [lv[-1]]])
    tol = model.design.unit.chord_tolerance
    return (_nurbs(rhino3dm, 1, 1, pts * scale, np.ones(pts.shape[:2]), ku, kv),
            (f"degree-1 NURBS through {len(lu)} x {len(lv)} samples: the build's lattice (which follows "
             f"unit.chord_tolerance = {tol:g} mm) with every step halved"))


def _is(obj, module: str, name: str) -> bool:
    """``isinstance(obj, module.name)`` without importing ``module``: when it has not been
    imported, nothing is an instance of its classes (the NURBS and quad modules import
    scipy.interpolate, a good part of a second, which a rectangle design never needs)."""
    mod = sys.modules.get(module)
    return mod is not None and isinstance(obj, getattr(mod, name))


def _halved(t: np.ndarray) -> np.ndarray:
    """Parameter samples ``t`` with the midpoint of every step added."""
    out = np.empty(2 * len(t) - 1)
    out[0::2] = t
    out[1::2] = 0.5 * (t[:-1] + t[1:])
    return out


def _nurbs(rhino3dm, p: int, q: int, points: np.ndarray, weights: np.ndarray, knots_u, knots_v):
    """rhino3dm surface from full knot vectors (openNURBS drops the first and last knot)."""
    nu, nv = weights.shape
    rational = not np.allclose(weights, 1.0)
    ns = rhino3dm.NurbsSurface.Create(3, rational, p + 1, q + 1, nu, nv)
    hom = np.concatenate([points * weights[..., None], weights[..., None]], axis=-1).tolist()
    cps = ns.Points
    for i in range(nu):
        for j in range(nv):
            cps[i, j] = rhino3dm.Point4d(*hom[i][j])
    for k, x in enumerate(np.asarray(knots_u, float)[1:-1].tolist()):
        ns.KnotsU[k] = x
    for k, x in enumerate(np.asarray(knots_v, float)[1:-1].tolist()):
        ns.KnotsV[k] = x
    return ns


# -- deterministic bytes -----------------------------------------------------------

_PROPERTIES_TABLE = 0x10000014
_ORIGINAL_FILE_NAME = 0x20008027
_REVISION_HISTORY = 0x20008021
_END_OF_FILE = 0x00007FFF
_OBJECT_TABLE = 0x10000013     # TCODE_OBJECT_TABLE: no CRC of its own, records inside
_END_OF_TABLE = 0xFFFFFFFF
_SHORT = 0x80000000             # typecode bit: the 8-byte field is a value, no data follows
_HAS_CRC = 0x00008000           # typecode bit: the data ends with a CRC-32 of itself
_HEADER = struct.Struct("<Iq")  # typecode, length (openNURBS >= 5 archives)
FIXED_TIME = (0, 0, 0, 1, 0, 100, 6, 0)  # struct tm of 2000-01-01 00:00:00, a Saturday


def _chunk(typecode: int, data: bytes) -> bytes:
    if typecode & _HAS_CRC:
        data = data + struct.pack("<I", zlib.crc32(data))
    return _HEADER.pack(typecode, len(data)) + data


def _wstring(text: str) -> bytes:
    units = (text + "\0").encode("utf-16-le")
    return struct.pack("<i", len(units) // 2) + units


def _fixed_revision_history(data: bytes) -> bytes:
    """Revision history chunk data (CRC stripped) with both times set to :data:`FIXED_TIME`."""
    out = bytearray(data[:1])                       # chunk version byte
    i = 1
    for _ in range(2):                              # (created by, created), (edited by, edited)
        (count,) = struct.unpack_from("<i", data, i)
        end = i + 4 + 2 * max(count, 0)
        out += data[i:end] + struct.pack("<8i", *FIXED_TIME)
        i = end + 32
    out += data[i:]                                 # revision count
    return bytes(out)


def _normalise(src: Path, dst: Path, file_name: str, extra: list[Path] = ()) -> None:
    """Copy the 3dm archive ``src`` to ``dst`` with its stamps made constant.

    openNURBS records the path the file was written to (a temporary one here)
    and the time of writing; both change the bytes from build to build. The
    properties table is rebuilt with ``file_name`` and :data:`FIXED_TIME`, every
    other chunk is copied as it is, and the end-of-file chunk gets the new length.
    The object records of the archives ``extra`` (written alike: the same tables
    but for their objects) are appended, in order, to the object table of ``src``.
    """
    tables = [_object_table(p) for p in extra]
    with open(src, "rb") as fi, open(dst, "wb") as fo:
        head = fi.read(32)
        if not head.startswith(b"3D Geometry File Format "):
            raise OSError(f"{src} is not a 3dm archive")
        fo.write(head)
        written = len(head)
        while True:
            raw = fi.read(_HEADER.size)
            if len(raw) < _HEADER.size:
                raise OSError(f"{src}: 3dm archive ends without its end-of-file chunk")
            typecode, length = _HEADER.unpack(raw)
            if typecode == _END_OF_FILE:
                fo.write(_HEADER.pack(typecode, 8) + struct.pack("<q", written + _HEADER.size + 8))
                return
            size = 0 if typecode & _SHORT else length
            if typecode == _PROPERTIES_TABLE:
                table = fi.read(size)
                chunk = _chunk(typecode, _fixed_properties(table, file_name))
                fo.write(chunk)
                written += len(chunk)
                continue
            if typecode == _OBJECT_TABLE and tables:
                # its records, the extra archives' records, then its end-of-table mark
                fo.write(_HEADER.pack(typecode, size + sum(n for _, _, n in tables)))
                written += _HEADER.size + _copy(fi, fo, size - _HEADER.size, src)
                for path, offset, n in tables:
                    with open(path, "rb") as fx:
                        fx.seek(offset)
                        written += _copy(fx, fo, n, path)
                end = fi.read(_HEADER.size)
                if len(end) < _HEADER.size or _HEADER.unpack(end)[0] != _END_OF_TABLE:
                    raise OSError(f"{src}: 3dm object table does not end with its end-of-table mark")
                fo.write(end)
                written += len(end)
                continue
            fo.write(raw)
            written += len(raw) + _copy(fi, fo, size, src)


def _copy(fi, fo, size: int, name) -> int:
    """Copy ``size`` bytes from ``fi`` to ``fo``; returns ``size``."""
    left = size
    while left:
        block = fi.read(min(left, 1 << 22))
        if not block:
            raise OSError(f"{name}: truncated 3dm archive")
        fo.write(block)
        left -= len(block)
    return size


def _object_table(path: Path) -> tuple[Path, int, int]:
    """``(path, offset, length)`` of the object records in the 3dm archive ``path`` (the
    object table's content without its end-of-table mark)."""
    with open(path, "rb") as fi:
        if not fi.read(32).startswith(b"3D Geometry File Format "):
            raise OSError(f"{path} is not a 3dm archive")
        while True:
            raw = fi.read(_HEADER.size)
            if len(raw) < _HEADER.size:
                raise OSError(f"{path}: 3dm archive has no object table")
            typecode, length = _HEADER.unpack(raw)
            size = 0 if typecode & _SHORT else length
            if typecode == _OBJECT_TABLE:
                start = fi.tell()
                fi.seek(start + size - _HEADER.size)
                end = fi.read(_HEADER.size)
                if len(end) < _HEADER.size or _HEADER.unpack(end)[0] != _END_OF_TABLE:
                    raise OSError(f"{path}: 3dm object table does not end with its end-of-table mark")
                return path, start, size - _HEADER.size
            if typecode == _END_OF_FILE:
                raise OSError(f"{path}: 3dm archive has no object table")
            fi.seek(size, 1)


def _fixed_properties(table: bytes, file_name: str) -> bytes:
    out = bytearray()
    i = 0
    while i < len(table):
        typecode, length = _HEADER.unpack_from(table, i)
        size = 0 if typecode & _SHORT else length
        data = table[i + _HEADER.size: i + _HEADER.size + size]
        i += _HEADER.size + size
        if typecode & _SHORT:
            out += _HEADER.pack(typecode, length)
            continue
        body = data[:-4] if typecode & _HAS_CRC else data
        if typecode & _HAS_CRC and struct.unpack("<I", data[-4:])[0] != zlib.crc32(body):
            raise OSError(f"3dm properties chunk {typecode:#x} has a bad CRC (unexpected layout)")
        if typecode == _ORIGINAL_FILE_NAME:
            body = _wstring(file_name)
        elif typecode == _REVISION_HISTORY:
            body = _fixed_revision_history(body)
        out += _chunk(typecode, body)
    return bytes(out)


__all__ = ["write_3dm", "plan_3dm", "Plan3dm", "design_surface", "unit_strings", "FILE_NAME", "SURFACE_LAYER", "RHINO_UNITS"]
