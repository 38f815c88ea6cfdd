"""``OUT/preview.glb``: the assembled model as binary glTF 2.0, coloured by typology.

One node per unit, named by its id, each with its own mesh (the STL's distinct
float32 vertices and its triangles, no normals: glTF viewers shade such meshes
flat) and the material of its typology; one material per typology present,
named by the typology, coloured as in :mod:`brickwork.export.colours` (converted
to the linear base colours glTF expects). Every unit node hangs under one root
node that turns the model's z-up into glTF's y-up and scales the manifest's
length unit to metres, so vertex coordinates stay exactly those of the STLs.
Unit nodes carry ``extras`` with row, column, typology, order (and plate when the
manifest has one).

Written directly rather than through trimesh: the binary buffer is streamed to
disk unit by unit (memory stays O(one unit) however large the build) and the
JSON is built in a fixed order, so the same folder gives the same bytes.
"""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import numpy as np

from brickwork.export import folder
from brickwork.export.colours import TYPOLOGY_COLOURS, srgb_to_linear
from brickwork.lengths import factor
from brickwork.typology import TYPOLOGIES

FILE_NAME = "preview.glb"
_FLOAT, _UINT32 = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_Z_UP_TO_Y_UP = [-0.7071067811865476, 0.0, 0.0, 0.7071067811865476]  # -90 degrees about x


def write_glb(out, model=None, design=None) -> Path:
    """Write ``OUT/preview.glb`` from ``OUT/manifest.json`` and ``OUT/units/*.stl``; returns its path."""
    out = Path(out)
    manifest = folder.load(out)
    units = folder.unit_entries(manifest)
    present = [t for t in TYPOLOGIES if any(e["typology"] == t for e in units)]
    material = {t: i for i, t in enumerate(present)}

    nodes = [{"name": "model", "rotation": _Z_UP_TO_Y_UP,
              "scale": [factor(manifest["length_unit"]) / 1000.0] * 3,
              "children": list(range(1, len(units) + 1))}]
    meshes, accessors, views = [], [], []
    final = out / FILE_NAME
    bin_path = out / f".{FILE_NAME}.bin"
    offset = 0
    try:
        with open(bin_path, "wb") as fb:
            for e, V, F in folder.iter_unit_meshes(out, units):
                pos = np.ascontiguousarray(V, dtype="<f4")       # exact: V holds float32 values
                idx = np.ascontiguousarray(F, dtype="<u4")
                for data, target in ((pos, _ARRAY_BUFFER), (idx, _ELEMENT_ARRAY_BUFFER)):
                    blob = data.tobytes()
                    fb.write(blob)
                    views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(blob), "target": target})
                    offset += len(blob)           # 12 n and 12 m bytes: always 4-aligned
                i = len(meshes)
                accessors.append({"bufferView": 2 * i, "componentType": _FLOAT, "count": len(pos),
                                  "type": "VEC3", "min": [float(x) for x in pos.min(axis=0)],
                                  "max": [float(x) for x in pos.max(axis=0)]})
                accessors.append({"bufferView": 2 * i + 1, "componentType": _UINT32, "count": idx.size,
                                  "type": "SCALAR"})
                meshes.append({"name": e["id"], "primitives": [{
                    "attributes": {"POSITION": 2 * i}, "indices": 2 * i + 1,
                    "material": material[e["typology"]], "mode": 4}]})
                extras = {k: e[k] for k in ("row", "column", "typology", "order")}
                if folder.plate_of(e) is not None:
                    extras["plate"] = folder.plate_of(e)
                nodes.append({"name": e["id"], "mesh": i, "extras": extras})
        gltf = {
            "asset": {"version": "2.0", "generator": "brickwork"},
            "scene": 0,
            "scenes": [{"name": manifest["design"]["name"], "nodes": [0]}],
            "nodes": nodes,
            "meshes": meshes,
            "materials": [{"name": t, "pbrMetallicRoughness": {
                "baseColorFactor": [round(srgb_to_linear(c), 6) for c in TYPOLOGY_COLOURS[t]] + [1.0],
                "metallicFactor": 0.0, "roughnessFactor": 0.8}} for t in present],
            "accessors": accessors,
            "bufferViews": views,
            "buffers": [{"byteLength": offset}],
        }
        text = json.dumps(gltf, separators=(",", ":"), allow_nan=False).encode("utf-8")
        text += b" " * (-len(text) % 4)
        with folder.replacing(final) as tmp:
            with open(tmp, "wb") as fo, open(bin_path, "rb") as fb:
                fo.write(struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + 8 + offset))
                fo.write(struct.pack("<I4s", len(text), b"JSON") + text)
                fo.write(struct.pack("<I4s", offset, b"BIN\0"))
                shutil.copyfileobj(fb, fo, 1 << 22)
    finally:
        bin_path.unlink(missing_ok=True)
    return final


__all__ = ["write_glb", "FILE_NAME"]
