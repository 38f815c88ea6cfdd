"""3MF plates (3MF core specification 1.3), written with the standard library.

A plate is a zip holding ``[Content_Types].xml``, ``_rels/.rels`` and
``3D/3dmodel.model``: one mesh object per unit, named by its id, placed on
the plate by its build item's transform. Meshes stream into the zip one at a
time, so a plate never holds more than one unit's mesh in memory.

The bytes are deterministic: fixed member order and timestamps (1980-01-01),
fixed attributes, numbers printed the same way every time (float32
coordinates with 9 significant digits, which round-trip float32 exactly).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from brickwork.errors import OutputError
from brickwork.export.manifest import round_sig

UNIT_NAMES = {"mm": "millimeter", "cm": "centimeter", "m": "meter", "in": "inch"}
NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
MODEL_PATH = "3D/3dmodel.model"
_DATE = (1980, 1, 1, 0, 0, 0)

CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>\n"
)
RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    f'<Relationship Target="/{MODEL_PATH}" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
    "</Relationships>\n"
)
_ZIP64_ABOVE = 1 << 30  # estimated model size (bytes) from which the member is written as zip64


def quoteattr(text: str) -> str:
    """``xml.sax.saxutils.quoteattr(text)``, the same characters escaped the same way (that module
    imports urllib, ssl and http.client, tens of milliseconds of every build, for this alone)."""
    for c, entity in (("&", "&amp;"), (">", "&gt;"), ("<", "&lt;"), ("\n", "&#10;"), ("\r", "&#13;"), ("\t", "&#9;")):
        text = text.replace(c, entity)
    if '"' not in text:
        return f'"{text}"'
    if "'" not in text:
        return f"'{text}'"
    return '"%s"' % text.replace('"', "&quot;")


def _info(name: str) -> zipfile.ZipInfo:
    zi = zipfile.ZipInfo(name, date_time=_DATE)
    zi.compress_type = zipfile.ZIP_DEFLATED
    zi.create_system = 3
    zi.external_attr = 0o644 << 16
    return zi


def transform_text(A, b) -> str:
    """3MF's 12 numbers for ``p' = A @ p + b`` (3MF multiplies row vectors: ``[x y z 1] M``)."""
    A = np.asarray(A, dtype=np.float64)
    nums = [A[j, i] for i in range(3) for j in range(3)] + [float(x) for x in b]
    return " ".join(repr(round_sig(float(x))) for x in nums)


def mesh_text(V, F) -> str:
    """``<mesh>`` of one object: (n, 3) float32-exact vertices, (m, 3) int triangles."""
    V = np.asarray(V, dtype=np.float32).astype(np.float64) + 0.0   # -0.0 -> 0.0
    F = np.asarray(F, dtype=np.int64)
    verts = ('<vertex x="%.9g" y="%.9g" z="%.9g"/>' * len(V)) % tuple(V.ravel().tolist())
    tris = ('<triangle v1="%d" v2="%d" v3="%d"/>' * len(F)) % tuple(F.ravel().tolist())
    return f"<mesh><vertices>{verts}</vertices><triangles>{tris}</triangles></mesh>"


def write_3mf(path, objects, placements, unit: str, size_hint: int = 0) -> None:
    """Write one plate.

    Parameters
    ----------
    path : Path
    objects : iterable of (name, V (n, 3), F (m, 3))
        The meshes, in their own coordinates and in ``unit``; consumed one at a time.
    placements : list of (A (3, 3), b (3,))
        One build-item transform per object, in the same order (``b`` in ``unit``).
    unit : "mm", "cm", "m" or "in"
    size_hint : int
        Rough size of the model text in bytes (e.g. the STL bytes), to switch to zip64.
    """
    if unit not in UNIT_NAMES:
        raise ValueError(f"3MF has no unit for {unit!r}; accepted: {', '.join(UNIT_NAMES)}")
    path = Path(path)
    try:
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(_info("[Content_Types].xml"), CONTENT_TYPES)
            zf.writestr(_info("_rels/.rels"), RELS)
            with zf.open(_info(MODEL_PATH), "w", force_zip64=size_hint > _ZIP64_ABOVE) as fh:
                fh.write((f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="{UNIT_NAMES[unit]}" '
                          f'xml:lang="en-US" xmlns="{NS}">\n'
                          '<metadata name="Application">brickwork</metadata>\n<resources>\n').encode())
                count = 0
                for k, (name, V, F) in enumerate(objects, start=1):
                    fh.write(f'<object id="{k}" name={quoteattr(str(name))} type="model">'.encode())
                    fh.write(mesh_text(V, F).encode())
                    fh.write(b"</object>\n")
                    count = k
                if count != len(placements):
                    raise ValueError(f"{count} objects but {len(placements)} placements")
                fh.write(b"</resources>\n<build>\n")
                for k, (A, b) in enumerate(placements, start=1):
                    fh.write(f'<item objectid="{k}" transform="{transform_text(A, b)}"/>\n'.encode())
                fh.write(b"</build>\n</model>\n")
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc
