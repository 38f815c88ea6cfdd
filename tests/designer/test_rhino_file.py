"""OUT/model.3dm read back with rhino3dm: objects, names, layers, colours, user strings, units, meshes."""

from __future__ import annotations

import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
import rhino3dm

from brickwork.design import load_design
from brickwork.export.colours import TYPOLOGY_COLOURS
from brickwork.export.manifest import read_manifest
from brickwork.export.rhino import FIXED_TIME, SURFACE_LAYER, design_surface, write_3dm
from brickwork.export.stl import read_stl
from brickwork.lengths import factor
from brickwork.model import Model
from brickwork.typology import TYPOLOGIES

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _read(out):
    f = rhino3dm.File3dm.Read(str(out / "model.3dm"))
    assert f is not None, "rhino3dm could not read model.3dm"
    return f


def _by_name(f):
    objs = {}
    for o in f.Objects:
        name = o.Attributes.Name
        assert name not in objs, f"two objects named {name}"
        objs[name] = o
    return objs


@pytest.mark.parametrize("name, unit_system", [("inch-wall", "Inches"), ("ring", "Millimeters")])
def test_objects_layers_strings_and_meshes_match_the_folder(folders, name, unit_system):
    out = folders(name)
    m = read_manifest(out / "manifest.json")
    f = _read(out)
    assert f.Settings.ModelUnitSystem == getattr(rhino3dm.UnitSystem, unit_system)
    layers = list(f.Layers)
    assert [layer.Name for layer in layers] == [SURFACE_LAYER, *TYPOLOGIES]
    colours = {layer.Name: tuple(layer.Color)[:3] for layer in layers}
    assert {t: colours[t] for t in TYPOLOGIES} == TYPOLOGY_COLOURS
    assert len({colours[t] for t in TYPOLOGIES}) == 9

    objs = _by_name(f)
    assert len(f.Objects) == len(m["units"]) + 1
    assert set(objs) == {e["id"] for e in m["units"]} | {SURFACE_LAYER}
    scale = factor(m["length_unit"]) / factor(m["design"]["units"])
    for e in m["units"]:
        o = objs[e["id"]]
        assert layers[o.Attributes.LayerIndex].Name == e["typology"]
        s = dict(o.Attributes.GetUserStrings())
        assert s["row"] == str(e["row"]) and s["column"] == str(e["column"])
        assert s["typology"] == e["typology"] and s["order"] == str(e["order"])
        plate = (e.get("print") or {}).get("plate", e.get("plate"))
        assert s["plate"] == ("-" if plate is None else str(plate))
        d = np.array([float(x) for x in s["insertion_direction"].split(",")])
        np.testing.assert_allclose(d, e["insertion_direction"], atol=1e-9)
        V, F = read_stl(out / e["file"])
        mesh = o.Geometry
        assert isinstance(mesh, rhino3dm.Mesh)
        assert len(mesh.Vertices) == len(V) and mesh.Faces.Count == len(F)
        got = np.array([[p.X, p.Y, p.Z] for p in mesh.Vertices.ToPoint3dArray()])
        # rhino3dm stores mesh vertices as float32: the unit conversion costs at most one float32 step
        step = float(np.spacing(np.float32(np.abs(V * scale).max())))
        np.testing.assert_allclose(got, V * scale, rtol=0, atol=step)
        faces = np.array([mesh.Faces[i][:3] for i in range(mesh.Faces.Count)])
        np.testing.assert_array_equal(faces, F)


def test_plate_user_strings_follow_the_manifest(folders, tmp_path, with_plates):
    out = with_plates(folders("inch-wall"), tmp_path / "plated", per_plate=4)
    write_3dm(out)
    objs = _by_name(_read(out))
    for e in read_manifest(out / "manifest.json")["units"]:
        assert objs[e["id"]].Attributes.GetUserString("plate") == str(1 + e["order"] // 4)
    bare = with_plates(folders("inch-wall"), tmp_path / "bare", per_plate=None)
    write_3dm(bare)
    assert {o.Attributes.GetUserString("plate") for o in _read(bare).Objects if o.Attributes.Name != SURFACE_LAYER} == {"-"}


def test_exact_surfaces_evaluate_like_the_design(folders):
    for name in ("saddle", "inch-wall", "trapezoid"):
        out = folders(name)
        m = read_manifest(out / "manifest.json")
        model = Model.from_manifest(m)
        srf = _by_name(_read(out))[SURFACE_LAYER]
        assert srf.Attributes.GetUserString("representation").startswith("exact NURBS")
        ns = srf.Geometry
        if not isinstance(ns, rhino3dm.NurbsSurface):
            ns = ns.ToNurbsSurface()
        du, dv = ns.Domain(0), ns.Domain(1)
        t = np.linspace(0.0, 1.0, 7)
        k = 1.0 / factor(m["design"]["units"])
        inner = model.surface
        while hasattr(inner, "inner"):     # the file keeps the form's own parameters
            inner = inner.inner
        for u in t:
            for v in t:
                p = ns.PointAt(du.T0 + u * (du.T1 - du.T0), dv.T0 + v * (dv.T1 - dv.T0))
                want = inner.evaluate(np.array(u), np.array(v)) * k
                assert np.allclose([p.X, p.Y, p.Z], want, atol=1e-9 * model.bbox_diagonal * k), (name, u, v)


def _worst_distance(ns, surface, scale, n=(121, 41)):
    """Largest distance between the file's surface and the design's, over a grid of parameters."""
    worst = 0.0
    for u in np.linspace(0.0, 1.0, n[0]):
        for v in np.linspace(0.0, 1.0, n[1]):
            p = ns.PointAt(float(u), float(v))
            q = surface.evaluate(np.array(u), np.array(v)) * scale
            worst = max(worst, float(np.linalg.norm(np.array([p.X, p.Y, p.Z]) - q)))
    return worst


def test_sampled_surfaces_stay_within_the_chord_tolerance(folders):
    out = folders("ring")
    m = read_manifest(out / "manifest.json")
    model = Model.from_manifest(m)
    srf = _by_name(_read(out))[SURFACE_LAYER]
    assert srf.Attributes.GetUserString("representation").startswith("degree-1 NURBS")
    k = 1.0 / factor(m["design"]["units"])
    worst = _worst_distance(srf.Geometry, model.surface, k)
    assert 0.0 < worst <= model.design.unit.chord_tolerance * k
    # a Coons patch (four curved edges), straight from the model
    coons = Model(load_design(EXAMPLES / "coons-wall.toml", {"rows": 2, "columns": 2}))
    ns, representation = design_surface(coons, 1.0)
    assert representation.startswith("degree-1 NURBS")
    assert 0.0 < _worst_distance(ns, coons.surface, 1.0) <= coons.design.unit.chord_tolerance


def test_bytes_carry_no_path_or_time(folders, tmp_path):
    out = folders("inch-wall")
    data = (out / "model.3dm").read_bytes()
    assert str(out).encode("utf-16-le") not in data
    assert "model.3dm\0".encode("utf-16-le") in data
    assert data.count(struct.pack("<8i", *FIXED_TIME)) == 2      # created and last edited
    copy = tmp_path / "elsewhere"
    shutil.copytree(out, copy)
    assert write_3dm(copy).read_bytes() == data                  # another folder, another time


@pytest.mark.parametrize("workers", [2, 3])
def test_workers_write_the_same_bytes(built, tmp_path, workers):
    # 64 units: shared out over the workers, their object records joined into one file
    out = built("standard-wall")
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    data = (out / "model.3dm").read_bytes()
    assert write_3dm(copy).read_bytes() == data
    assert write_3dm(copy, workers=workers).read_bytes() == data
    assert not [p.name for p in copy.iterdir() if p.name.startswith(".")]    # no raw archive left behind
