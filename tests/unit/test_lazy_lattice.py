"""The lattice is evaluated per cell where it is needed (workers do not hold the grid's).

A point's value must not depend on the batch it is evaluated in, so that neighbours share
their interface points exactly: every cell's lattice equals, bit for bit, its slice of the
whole-grid arrays, and whole-grid figures computed over column blocks equal those of the
full arrays.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["ring-wall", "shell", "curved-wall", "coons-wall"])
def test_cell_lattices_are_the_slices_of_the_whole_grid(name, monkeypatch):
    from brickwork.design import load_design
    from brickwork.model import Model

    design = load_design(ROOT / "examples" / f"{name}.toml")
    lazy = Model(design)
    monkeypatch.setattr(Model, "_BLOCK_POINTS", 97)     # many small blocks
    full = Model(design)
    inner, outer = full.inner, full.outer                 # built from the blocks
    g = full.grid
    assert inner.shape == (len(g.lattice_u), len(g.lattice_v), 3)
    for r in range(g.rows):
        for c in range(g.columns):
            a = lazy.cell_lattice(r, c)
            i0, i1 = g.col_index[c], g.col_index[c + 1]
            j0, j1 = g.row_index[r], g.row_index[r + 1]
            assert np.array_equal(a[:, :, 0], inner[i0:i1 + 1, j0:j1 + 1])
            assert np.array_equal(a[:, :, 1], outer[i0:i1 + 1, j0:j1 + 1])
            assert np.array_equal(a, full.cell_lattice(r, c))
    if g.closed_u:                                        # the seam is the first column, exactly
        assert np.array_equal(inner[-1], inner[0]) and np.array_equal(outer[-1], outer[0])
    assert "_whole" not in lazy.__dict__                  # cells never needed the whole grid


def test_block_figures_equal_the_full_arrays(monkeypatch):
    from brickwork.design import load_design
    from brickwork.job.bedfit import _lattice_extents
    from brickwork.model import Model
    from brickwork.unit.connectors import cell_sizes

    design = load_design(ROOT / "examples" / "curved-wall.toml")
    monkeypatch.setattr(Model, "_BLOCK_POINTS", 97)
    blocks = Model(design)
    whole = Model(design)
    whole.inner                                           # noqa: B018  (full arrays first)
    assert cell_sizes(blocks) == cell_sizes(whole)
    assert np.array_equal(_lattice_extents(blocks), _lattice_extents(whole))
    assert blocks.reach == whole.reach and blocks.bbox_diagonal == whole.bbox_diagonal
    pts = np.concatenate([whole.inner.reshape(-1, 3), whole.outer.reshape(-1, 3)])
    assert whole.reach == float(np.abs(pts).max())
