"""OUT/preview.glb parsed back: its own JSON chunk, and trimesh as an independent reader."""

from __future__ import annotations

import json
import shutil
import struct

import numpy as np
import pytest
import trimesh

from brickwork.export.colours import TYPOLOGY_COLOURS, srgb_to_linear
from brickwork.export.glb import write_glb
from brickwork.export.manifest import read_manifest
from brickwork.export.stl import read_stl
from brickwork.lengths import factor
from brickwork.typology import TYPOLOGIES


def _chunks(path):
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    jlen, jtype = struct.unpack_from("<I4s", data, 12)
    assert jtype == b"JSON" and jlen % 4 == 0
    gltf = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack_from("<I4s", data, 20 + jlen)
    assert btype == b"BIN\0" and 28 + jlen + blen == len(data)
    return gltf, data[28 + jlen:]


@pytest.mark.parametrize("name", ["inch-wall", "ring"])
def test_nodes_materials_and_buffers_match_the_folder(folders, name):
    out = folders(name)
    m = read_manifest(out / "manifest.json")
    gltf, blob = _chunks(out / "preview.glb")
    units = sorted(m["units"], key=lambda e: e["order"])
    root = gltf["nodes"][gltf["scenes"][gltf["scene"]]["nodes"][0]]
    assert root["scale"] == [pytest.approx(factor(m["length_unit"]) / 1000.0)] * 3
    children = [gltf["nodes"][i] for i in root["children"]]
    assert [n["name"] for n in children] == [e["id"] for e in units]
    assert len(gltf["nodes"]) == len(units) + 1

    present = [t for t in TYPOLOGIES if any(e["typology"] == t for e in units)]
    mats = gltf["materials"]
    assert [mt["name"] for mt in mats] == present
    for mt in mats:
        want = [srgb_to_linear(c) for c in TYPOLOGY_COLOURS[mt["name"]]] + [1.0]
        assert mt["pbrMetallicRoughness"]["baseColorFactor"] == pytest.approx(want, abs=1e-6)

    total = 0
    for node, e in zip(children, units):
        prim = gltf["meshes"][node["mesh"]]["primitives"][0]
        assert mats[prim["material"]]["name"] == e["typology"]
        assert node["extras"]["typology"] == e["typology"] and node["extras"]["order"] == e["order"]
        pos = gltf["accessors"][prim["attributes"]["POSITION"]]
        idx = gltf["accessors"][prim["indices"]]
        V, F = read_stl(out / e["file"])
        assert pos["count"] == len(V) and idx["count"] == F.size
        view = gltf["bufferViews"][pos["bufferView"]]
        got = np.frombuffer(blob, "<f4", count=3 * pos["count"], offset=view["byteOffset"]).reshape(-1, 3)
        np.testing.assert_array_equal(got, V.astype(np.float32))      # exact: the STL's float32 values
        assert pos["min"] == pytest.approx(V.min(axis=0).tolist(), rel=0, abs=0)
        view = gltf["bufferViews"][idx["bufferView"]]
        tri = np.frombuffer(blob, "<u4", count=idx["count"], offset=view["byteOffset"]).reshape(-1, 3)
        np.testing.assert_array_equal(tri, F)
        total += len(V)
    assert gltf["buffers"][0]["byteLength"] == len(blob)
    assert total == sum(a["count"] for a in gltf["accessors"] if a["type"] == "VEC3")


def test_trimesh_reads_the_same_scene(folders):
    out = folders("ring")
    m = read_manifest(out / "manifest.json")
    scene = trimesh.load(out / "preview.glb", force="scene")
    assert sorted(scene.geometry) == sorted(e["id"] for e in m["units"])
    k = factor(m["length_unit"]) / 1000.0
    for e in m["units"]:
        geom = scene.geometry[e["id"]]
        V, F = read_stl(out / e["file"])
        assert len(geom.vertices) == len(V) and len(geom.faces) == len(F)
        assert geom.visual.material.name == e["typology"]
        # the root node turns z-up millimetres into y-up metres
        matrix, _ = scene.graph[e["id"]]
        world = trimesh.transformations.transform_points(geom.vertices, matrix)
        want = np.column_stack([V[:, 0], V[:, 2], -V[:, 1]]) * k
        np.testing.assert_allclose(world, want, atol=1e-9)


def test_same_folder_same_bytes(folders, tmp_path):
    out = folders("inch-wall")
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    assert write_glb(copy).read_bytes() == (out / "preview.glb").read_bytes()
    assert not any(p.name.startswith(".") for p in copy.iterdir())   # no temporary file left
