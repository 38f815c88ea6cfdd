"""folder.keeping_unit_meshes: the writers share one read of each unit STL, read-only, within budget."""

from __future__ import annotations

import numpy as np
import pytest

from brickwork.export import folder
from brickwork.export.stl import read_stl, write_stl


def _stl(path, shift=0.0):
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32) + np.float32(shift)
    write_stl(path, V, np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]))
    return path


def test_meshes_are_read_once_inside_the_block_and_fresh_outside(tmp_path):
    a, b = _stl(tmp_path / "a.stl"), _stl(tmp_path / "b.stl", 5.0)
    with folder.keeping_unit_meshes():
        first = folder.read_unit_mesh(a)
        assert folder.read_unit_mesh(a) is first
        assert not first[0].flags.writeable and not first[1].flags.writeable
        with pytest.raises(ValueError):
            first[0] += 1.0                                   # nobody can change a kept mesh
        other = folder.read_unit_mesh(b)
        assert other is not first
        for got, want in zip(first, read_stl(a)):
            assert np.array_equal(got, want) and got.dtype == want.dtype
    assert folder.read_unit_mesh(a) is not first              # the block is over: read again
    assert folder.read_unit_mesh(a)[0].flags.writeable


def test_past_the_budget_meshes_are_read_as_before(tmp_path):
    a = _stl(tmp_path / "a.stl")
    size = sum(x.nbytes for x in read_stl(a))
    with folder.keeping_unit_meshes(max_bytes=size - 1):
        m = folder.read_unit_mesh(a)
        assert folder.read_unit_mesh(a) is not m and m[0].flags.writeable
