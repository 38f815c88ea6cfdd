"""A hand-built output folder for ``brickwork check`` tests.

``build_out(root, ...)`` (the ``make_out`` fixture) writes a rows x columns wall of 10 x 6 x 10 mm box
cells (columns along x, rows along z, thickness along y). Each unit carries a
prism tab into its right neighbour and into the unit above; the receiving unit
has a notch equal to the tab grown by ``notch_grow x tolerance`` on every side, swept
along the receiver's insertion direction ``DIRECTION`` (down and to the left), so
that every unit slides into place, bottom row first, left to right.
The nominal cells come from a fake ``brickwork.model.Model`` that the fixture
installs with monkeypatch.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from brickwork import lengths
from brickwork.export.manifest import write_manifest
from brickwork.export.stl import write_stl

CELL = (10.0, 6.0, 10.0)
TOL = 0.2
OVERCUT = 1.0
DIRECTION = (-2 ** -0.5, 0.0, -2 ** -0.5)   # every unit's insertion direction
SWEEP = 20.0                                # notch sweep length (mm), beyond the cell


def _box(lo, hi):
    import manifold3d

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return manifold3d.Manifold.cube(list(hi - lo)).translate(list(lo))


def cell_box(row, col):
    return _box((col * CELL[0], 0.0, row * CELL[2]), ((col + 1) * CELL[0], CELL[1], (row + 1) * CELL[2]))


def right_tab(row, col, grow=0.0, overcut=OVERCUT):
    """Tab on the right face of (row, col): 2 deep, 4 tall, 3 thick (plus ``grow`` all round)."""
    x1 = (col + 1) * CELL[0]
    zc = (row + 0.5) * CELL[2]
    return _box((x1 - overcut, 1.5 - grow, zc - 2 - grow), (x1 + 2 + grow, 4.5 + grow, zc + 2 + grow))


def top_tab(row, col, grow=0.0, overcut=OVERCUT):
    z1 = (row + 1) * CELL[2]
    xc = (col + 0.5) * CELL[0] + 0.2 * CELL[0]       # off centre, clear of the right notch
    return _box((xc - 2 - grow, 1.5 - grow, z1 - overcut), (xc + 2 + grow, 4.5 + grow, z1 + 2 + grow))


def swept(solid, direction=DIRECTION, length=SWEEP):
    """``solid`` swept along ``direction`` for ``length`` mm (convex hull; the notches are boxes)."""
    return (solid + solid.translate([length * x for x in direction])).hull()


def ident(row, col):
    return chr(ord("A") + row) + str(col + 1)


class FakeShell:
    """X(u, v, t) of the hand-built wall: u along x, v along z, t along y (mm)."""

    def __init__(self, rows, columns):
        self.size = (columns * CELL[0], rows * CELL[2])

    def points(self, u, v, t):
        u, v, t = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float), np.asarray(t, float))
        return np.stack([u * self.size[0], t, v * self.size[1]], axis=-1)


class FakeModel:
    """The nominal model of the hand-built wall: box cells on a planar lattice."""

    def __init__(self, manifest):
        from types import SimpleNamespace

        self.manifest = manifest
        rows, columns = manifest["grid"]["rows"], manifest["grid"]["columns"]
        self.grid = SimpleNamespace(rows=rows, columns=columns, closed_u=False,
                                    lattice_u=np.linspace(0.0, 1.0, columns + 1),
                                    lattice_v=np.linspace(0.0, 1.0, rows + 1))
        self.shell = FakeShell(rows, columns)
        self.thickness = CELL[1]
        uu, vv = np.meshgrid(self.grid.lattice_u, self.grid.lattice_v, indexing="ij")
        self.inner = self.shell.points(uu, vv, 0.0)
        self.outer = self.shell.points(uu, vv, CELL[1])
        self.design = SimpleNamespace(unit=SimpleNamespace(chord_tolerance=0.1))

    def cell_lattice(self, row, col):
        """(2, 2, 2, 3): u, v, t corners of the cell's box."""
        lat = np.empty((2, 2, 2, 3))
        for i, x in enumerate((col * CELL[0], (col + 1) * CELL[0])):
            for j, z in enumerate((row * CELL[2], (row + 1) * CELL[2])):
                for k, y in enumerate((0.0, CELL[1])):
                    lat[i, j, k] = (x, y, z)
        return lat

    def cell_body(self, row, col):
        from brickwork.unit.block import block_mesh

        return block_mesh(self.cell_lattice(row, col))

    @classmethod
    def from_manifest(cls, manifest):
        return cls(manifest)

    def cell_mesh(self, row, col):
        m = cell_box(row, col).to_mesh64()
        return np.array(m.vert_properties[:, :3], dtype=np.float64), np.array(m.tri_verts, dtype=np.int64)


@dataclass
class Out:
    path: Path
    manifest: dict


@pytest.fixture
def fake_model(monkeypatch):
    import brickwork.model

    monkeypatch.setattr(brickwork.model, "Model", FakeModel, raising=False)
    return FakeModel


def build_out(
    root: Path,
    rows=1,
    columns=2,
    notch_grow=1.0,
    length_unit="mm",
    bed=(200.0, 200.0, 200.0),
    shift=None,            # {id: (dx, dy, dz)} moves a unit's body off its cell (mm)
    drop_triangle=None,    # id whose last triangle is dropped from its STL
    refine=1,              # split every edge this many times (more triangles, same solid)
    loose_t=0.0,           # notches reach this x tolerance further on their t+ (+y) side only
) -> Out:
    f = lengths.factor(length_unit)
    root.mkdir(parents=True, exist_ok=True)
    (root / "units").mkdir()
    shift = shift or {}
    units = []
    total = {"shell": 0.0, "clearance": 0.0}
    for r in range(rows):
        for c in range(columns):
            uid = ident(r, c)
            cell = cell_box(r, c)
            body = cell
            tabs = []
            if c + 1 < columns:
                body = body + right_tab(r, c)
                tabs.append({"side": "right", "into": ident(r, c + 1)})
            if r + 1 < rows:
                body = body + top_tab(r, c)
                tabs.append({"side": "top", "into": ident(r + 1, c)})
            clearance = 0.0
            for tab_fn, (rr, cc) in ((right_tab, (r, c - 1)), (top_tab, (r - 1, c))):
                if rr < 0 or cc < 0:
                    continue
                notch = swept(tab_fn(rr, cc, grow=notch_grow * TOL, overcut=OVERCUT + 1.0))
                if loose_t:
                    notch = notch + notch.translate([0.0, loose_t * TOL, 0.0])
                body = body - notch
                clearance += (notch ^ cell).volume() - (tab_fn(rr, cc) ^ cell).volume()
            if uid in shift:
                body = body.translate(list(shift[uid]))
            if refine > 1:
                body = body.refine(refine)
            assert body.status().name == "NoError"
            mesh = body.to_mesh64()
            V32 = (np.asarray(mesh.vert_properties[:, :3]) / f).astype(np.float32)
            F = np.asarray(mesh.tri_verts, dtype=np.int64)
            if uid == drop_triangle:
                F = F[:-1]
            write_stl(root / "units" / f"{uid}.stl", V32, F)
            V = V32.astype(np.float64)
            vol = float(np.einsum("ij,ij->", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])) / 6)
            total["shell"] += cell.volume()
            total["clearance"] += clearance
            units.append({
                "id": uid, "row": r, "column": c, "typology": "X", "file": f"units/{uid}.stl",
                "volume": vol, "bbox": [V.min(0).tolist(), V.max(0).tolist()],
                "neighbours": {}, "insertion_direction": list(DIRECTION), "order": len(units),
                "tabs": tabs, "removed": {"void": 0.0, "label": 0.0, "notch_clearance": clearance / f**3},
                "labelled": False,
            })
    manifest = {
        "brickwork_version": "test", "length_unit": length_unit,
        "design": {"connectors": {"tolerance": TOL}, "printer": {"bed": list(bed)}},
        "grid": {"rows": rows, "columns": columns, "closed_u": False},
        "assembly": {"order": "bottom row first, left to right", "ring_closure": None},
        "totals": {"units": len(units), "volume": sum(u["volume"] for u in units),
                   "shell_volume": total["shell"] / f**3, "removed_void": 0.0, "removed_label": 0.0,
                   "notch_clearance": total["clearance"] / f**3},
        "units": units,
    }
    write_manifest(root / "manifest.json", manifest)
    return Out(root, manifest)


@pytest.fixture
def make_out(fake_model):
    return build_out
