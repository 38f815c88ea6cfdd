"""joint_gap: a mortar joint (or print oversize) between neighbouring units.

Each unit gives up half the gap on every side it shares with a neighbour, so the
interface faces of neighbours stand ``joint_gap`` apart and the free edges (the
assembly's outline) stay where the design puts them; tabs keep the gap too
(clearance = tolerance + joint_gap per side, measured by ``brickwork check``).
All figures are measured on the written STL files.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _design_text(example: str, gap: float | None, rows: int, columns: int) -> str:
    text = (ROOT / "examples" / f"{example}.toml").read_text(encoding="utf-8")
    text = re.sub(r"(?m)^rows = \d+", f"rows = {rows}", text)
    text = re.sub(r"(?m)^columns = \d+", f"columns = {columns}", text)
    if gap is not None:
        if "[connectors]\n" not in text:
            text += "\n[connectors]\n"
        text = text.replace("[connectors]\n", f"[connectors]\njoint_gap = {gap}\n")
    return text


def _build(tmp_path, name, text):
    from brickwork.design import load_design
    from brickwork.pipeline import build

    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / name
    build(load_design(path), out, workers=1, progress=False)
    return out


def _units(out):
    import trimesh

    man = json.loads((out / "manifest.json").read_text())
    return man, {(u["row"], u["column"]): trimesh.load(out / u["file"], force="mesh") for u in man["units"]}


def _manifold(mesh):
    import manifold3d as m3

    return m3.Manifold(m3.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                               tri_verts=np.asarray(mesh.faces, np.uint32)))


@pytest.mark.parametrize("example, gap_in_file, gap_mm, rows, columns", [
    ("shell", 1.0, 1.0, 3, 4),                 # saddle, mm
    ("ring-wall", 0.8, 0.8, 2, 6),             # closed ring: the seam has the gap too
    ("curved-wall", 0.04, 1.016, 4, 5),        # inches in the file
])
def test_interfaces_stand_the_gap_apart_and_the_outline_keeps_its_size(tmp_path, example, gap_in_file,
                                                                       gap_mm, rows, columns):
    from brickwork.verify.check import run_check

    out = _build(tmp_path, "gap", _design_text(example, gap_in_file, rows, columns))
    ref = _build(tmp_path, "nogap", _design_text(example, None, rows, columns))
    man, units = _units(out)
    _, ref_units = _units(ref)
    assert man["design"]["printer"]["joint_gap"] == pytest.approx(gap_mm, rel=1e-12)
    f = {"mm": 1.0, "in": 25.4, "cm": 10.0, "m": 1000.0}[man["length_unit"]]

    # the check passes and measures tolerance + gap on every side of every tab
    report = run_check(out)
    assert report.ok, report.failures[:5]
    tol = man["design"]["connectors"]["tolerance"]
    fit = report.figures["fit"]
    assert fit["joints_measured"] > 0
    lo, hi = fit["min_side_clearance"], fit["max_side_clearance"]
    assert fit["expected_clearance"] == pytest.approx(tol + gap_mm, rel=1e-9)
    assert 0.97 * (tol + gap_mm) <= lo <= hi <= 1.03 * (tol + gap_mm)

    # neighbours: the closest approach is the gap (their interface faces), never less
    gaps = []
    ms = {k: _manifold(m) for k, m in units.items()}
    for (r, c), m in ms.items():
        for nb in ((r, (c + 1) % columns if man["grid"].get("closed_u") else c + 1), (r + 1, c)):
            if nb in ms and nb != (r, c):
                gaps.append(m.min_gap(ms[nb], 3.0 * gap_mm / f) * f)
    assert len(gaps) >= rows * (columns - 1)
    assert min(gaps) >= 0.995 * gap_mm and max(gaps) <= 1.005 * gap_mm, (min(gaps), max(gaps))

    # the assembly keeps its design size: free edges stay where the design has them
    # (the lattice is re-sampled inside the set-back cells: within the chord tolerance)
    chord = man["design"]["unit"]["chord_tolerance"]
    lo_g = np.min([m.bounds[0] for m in units.values()], axis=0) * f
    hi_g = np.max([m.bounds[1] for m in units.values()], axis=0) * f
    lo_r = np.min([m.bounds[0] for m in ref_units.values()], axis=0) * f
    hi_r = np.max([m.bounds[1] for m in ref_units.values()], axis=0) * f
    assert np.abs(lo_g - lo_r).max() <= chord and np.abs(hi_g - hi_r).max() <= chord
    # ... and each unit is smaller than its gap-free twin (half the gap off each shared side)
    assert all(units[k].volume < ref_units[k].volume for k in units)


def test_no_gap_means_no_change(tmp_path):
    """joint_gap = 0 written out gives the same bytes as no joint_gap at all."""
    a = _build(tmp_path, "zero", _design_text("standard-wall", 0.0, 2, 3))
    b = _build(tmp_path, "none", _design_text("standard-wall", None, 2, 3))
    for p in sorted((b / "units").glob("*.stl")):
        assert (a / "units" / p.name).read_bytes() == p.read_bytes(), p.name


@pytest.mark.parametrize("value, key, words", [
    ("-1", "connectors.joint_gap", "0 or more"),
    ('"wide"', "connectors.joint_gap", ""),
    ("nan", "connectors.joint_gap", ""),
    ("5", "connectors.joint_gap", "too wide"),        # the notch would cut through a 10 mm shell's skin
])
def test_bad_joint_gap_is_refused_naming_the_key(tmp_path, value, key, words):
    from brickwork.design import load_design
    from brickwork.errors import DesignError

    text = (ROOT / "examples" / "shell.toml").read_text(encoding="utf-8")
    path = tmp_path / "bad.toml"
    path.write_text(text + f"\n[connectors]\njoint_gap = {value}\n", encoding="utf-8")
    with pytest.raises(DesignError) as exc:
        load_design(path)
    assert exc.value.key == key
    assert words in str(exc.value)
