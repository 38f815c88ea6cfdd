"""edge_defects: closed and consistently oriented meshes pass, every kind of defect is named."""

from __future__ import annotations

import numpy as np

from brickwork.unit.block import block_mesh
from brickwork.verify.solids import edge_defects


def _box():
    g = np.stack(np.meshgrid(np.arange(3.0), np.arange(2.0), np.arange(4.0), indexing="ij"), axis=-1)
    v, f, _ = block_mesh(g)
    return len(v), f.copy()


def test_closed_meshes_pass_in_any_triangle_order():
    n, f = _box()
    assert edge_defects(f, n) is None
    rng = np.random.default_rng(0)
    assert edge_defects(f[rng.permutation(len(f))][:, [1, 2, 0]], n) is None
    assert edge_defects(np.concatenate([f, f + n]), 2 * n) is None      # two closed shells


def test_defects_are_named():
    n, f = _box()
    assert "no triangles" in edge_defects(f[:0], n)
    assert "without an opposite" in edge_defects(f[1:], n)                       # open
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    assert "more than once" in edge_defects(flipped, n)                          # inconsistent
    assert "more than once" in edge_defects(np.concatenate([f, f[:2]]), n)        # repeated
    assert "more than once" in edge_defects(np.concatenate([f, f[:, ::-1]]), n)   # both ways
    bad = f.copy()
    bad[3, 1] = bad[3, 0]
    assert "degenerate" in edge_defects(bad, n)
    assert "degenerate" in edge_defects(np.array([[0, 1, 1], [1, 0, 1]]), 2)
