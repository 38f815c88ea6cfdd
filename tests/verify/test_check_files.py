"""Issue 3: the check on worker processes gives the serial report; model.3dm and the 3MF plates
are read back and must list exactly the manifest's ids (failures name the id)."""

from __future__ import annotations

import hashlib
import re
import shutil
import zipfile
from pathlib import Path

import pytest

from brickwork.design import load_design
from brickwork.export.manifest import read_manifest
from brickwork.export.stl import read_stl, write_stl
from brickwork.pipeline import build
from brickwork.verify.check import report_text, run_check

DESIGN = """name = "small wall"
units = "mm"
[form]
kind = "two-curves"
bottom = [[0, 0, 0], [50, 20, 0], [100, 0, 0], [150, -20, 0], [200, 0, 0]]
top = [[0, 10, 75], [50, 30, 75], [100, 10, 75], [150, -10, 75], [200, 10, 75]]
degree = 3
[grid]
rows = 3
columns = 4
[unit]
thickness = 12
void = true
label = "back"
[printer]
profile = "prusa-mk4"
"""


def digests(root: Path) -> dict:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("files")
    (root / "d.toml").write_text(DESIGN)
    d = load_design(root / "d.toml")
    build(d, root / "w1", workers=1, verify=True)
    build(d, root / "w2", workers=2, verify=True)
    return root


def test_two_workers_write_the_same_bytes(built):
    a, b = digests(built / "w1"), digests(built / "w2")
    assert len(a) > 12 + 5 and "check.json" in a and "model.3dm" in a
    assert a == b
    m = read_manifest(built / "w1" / "manifest.json")
    assert m["deliverables"] == ["plates", "rhino", "glb", "guide"]
    rep = run_check(built / "w1")
    assert rep.ok, rep.failures
    assert rep.figures["rhino"]["checked"] and rep.figures["rhino"]["meshes"] == 12
    assert rep.figures["plates"]["checked"] and rep.figures["plates"]["units_placed"] == 12


def test_parallel_report_equals_serial_on_a_broken_folder(built, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(built / "w1", bad)
    m = read_manifest(bad / "manifest.json")
    files = [bad / u["file"] for u in m["units"]]
    V, F = read_stl(files[5])
    write_stl(files[5], V + [0.6, 0.4, 0.3], F)     # moved into its neighbours
    V, F = read_stl(files[9])
    write_stl(files[9], V * 1.003, F)               # grown: tabs too tight, volume off
    files[2].unlink()                               # gone
    one = run_check(bad, workers=1)
    two = run_check(bad, workers=2)
    assert not one.ok
    families = {f.split(":")[0] for f in one.failures}
    assert {"ids", "solids", "overlap", "assembly"} <= families, families
    assert report_text(one) == report_text(two)


def _rewrite_3dm(src: Path, dst: Path, rename: dict | None = None, drop: set | None = None, layer=None):
    import rhino3dm

    f = rhino3dm.File3dm.Read(str(src))
    g = rhino3dm.File3dm()
    g.Settings.ModelUnitSystem = f.Settings.ModelUnitSystem
    for layer_ in f.Layers:
        g.Layers.Add(layer_)
    for obj in f.Objects:
        if not isinstance(obj.Geometry, rhino3dm.Mesh):
            continue
        a = obj.Attributes
        if drop and a.Name in drop:
            continue
        if rename and a.Name in rename:
            a.Name = rename[a.Name]
        if layer and a.Name == layer[0]:
            a.LayerIndex = layer[1]
        g.Objects.AddMesh(obj.Geometry, a)
    assert g.Write(str(dst), 7)


@pytest.fixture()
def copy(built, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(built / "w1", out)
    return out


def test_3dm_dropped_renamed_or_misplaced_unit_fails_naming_it(copy):
    m = read_manifest(copy / "manifest.json")
    ids = [u["id"] for u in m["units"]]
    src = copy / "orig.3dm"
    shutil.move(copy / "model.3dm", src)
    _rewrite_3dm(src, copy / "model.3dm")           # the same content, written again: passes
    rep = run_check(copy)
    assert rep.ok, rep.failures
    _rewrite_3dm(src, copy / "model.3dm", drop={ids[3]})
    fails = [f for f in run_check(copy).failures if f.startswith("rhino:")]
    assert fails == [f"rhino: {ids[3]} is in the manifest but model.3dm has no mesh named {ids[3]}"]
    _rewrite_3dm(src, copy / "model.3dm", rename={ids[4]: "ZZ9"})
    fails = "\n".join(run_check(copy).failures)
    assert f"rhino: {ids[4]} is in the manifest but model.3dm has no mesh named {ids[4]}" in fails
    assert "rhino: model.3dm holds a unit mesh named 'ZZ9' that is not in the manifest" in fails
    typ = {u["id"]: u["typology"] for u in m["units"]}
    _rewrite_3dm(src, copy / "model.3dm", layer=(ids[0], 0))     # onto the design surface's layer
    fails = "\n".join(run_check(copy).failures)
    assert f"rhino: {ids[0]} is on layer 'design surface' of model.3dm, not on its typology's layer '{typ[ids[0]]}'" \
        in fails


def test_missing_3dm_fails_only_when_the_build_wrote_it(copy, tmp_path):
    (copy / "model.3dm").unlink()
    rep = run_check(copy)
    assert "rhino: model.3dm is missing (the build wrote it)" in rep.failures
    out = tmp_path / "skipped"
    (tmp_path / "d.toml").write_text(DESIGN)
    build(load_design(tmp_path / "d.toml"), out, workers=1, skip=frozenset({"rhino", "plates"}))
    assert not (out / "model.3dm").exists() and not (out / "plates").exists()
    rep = run_check(out)
    assert rep.ok, rep.failures
    assert rep.figures["rhino"] == {"checked": False, "file": "model.3dm", "why": "not written by this build",
                                    "ok": True}
    assert rep.figures["plates"]["checked"] is False


def _rewrite_3mf(path: Path, edit):
    with zipfile.ZipFile(path) as zf:
        members = [(i, zf.read(i.filename)) for i in zf.infolist()]
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for info, data in members:
            zf.writestr(info, edit(data.decode()).encode() if info.filename == "3D/3dmodel.model" else data)


def test_3mf_renamed_or_dropped_object_fails_naming_it(copy):
    m = read_manifest(copy / "manifest.json")
    entry = m["plates"]["files"][0]
    path = copy / entry["file"]
    first, second = entry["ids"][0], entry["ids"][1]
    orig = path.read_bytes()
    _rewrite_3mf(path, lambda t: t.replace(f'name="{first}"', 'name="QQ1"'))
    fails = "\n".join(run_check(copy).failures)
    assert f"plates: {first} is on {entry['file']} by its entry in plates.files but the file has no object " \
           f"named {first}" in fails
    assert f"plates: {entry['file']} holds an object named 'QQ1'" in fails
    assert f"plates: {first} is in 0 plate files, not exactly one" in fails
    path.write_bytes(orig)

    def drop(text):
        k = re.search(rf'<object id="([0-9]+)" name="{second}"', text).group(1)
        text = re.sub(rf'<object id="{k}" name="{second}".*?</object>\n', "", text, flags=re.S)
        return re.sub(rf'<item objectid="{k}" [^>]*/>\n', "", text)

    _rewrite_3mf(path, drop)
    fails = "\n".join(run_check(copy).failures)
    assert f"plates: {second} is on {entry['file']} by the units' print.plate_file but the file has no object " \
           f"named {second}" in fails
    assert f"plates: {second} is in 0 plate files, not exactly one" in fails
    path.unlink()
    assert f"plates: {entry['file']} is missing (the build wrote it)" in run_check(copy).failures
