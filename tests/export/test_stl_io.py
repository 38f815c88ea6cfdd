"""Binary STL write/read round trips."""

from __future__ import annotations

import numpy as np
import pytest

from brickwork.errors import OutputError
from brickwork.export.stl import HEADER, read_stl, write_stl


def _box():
    import manifold3d

    mesh = manifold3d.Manifold.cube([1.1, 2.3, 3.7]).translate([0.1, -0.2, 5.3]).to_mesh()
    return np.array(mesh.vert_properties[:, :3], dtype=np.float32), np.array(mesh.tri_verts, dtype=np.int64)


def test_round_trip_is_float32_exact(tmp_path):
    V, F = _box()
    p = tmp_path / "a.stl"
    write_stl(p, V, F)
    V2, F2 = read_stl(p)
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    assert len(V2) == len(V)                         # exact merge, nothing lost or split
    np.testing.assert_array_equal(V2[F2], V.astype(np.float64)[F])   # same triangles, same order


def test_bytes_are_deterministic_and_layout(tmp_path):
    V, F = _box()
    a, b = tmp_path / "a.stl", tmp_path / "b.stl"
    write_stl(a, V, F)
    write_stl(b, V.copy(), F.copy())
    data = a.read_bytes()
    assert data == b.read_bytes()
    assert data[:80] == HEADER and HEADER.startswith(b"brickwork binary STL")
    assert len(data) == 84 + 50 * len(F)
    rec = np.frombuffer(data, offset=84, dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    assert (rec["a"] == 0).all()
    np.testing.assert_allclose(np.linalg.norm(rec["n"], axis=1), 1.0, rtol=1e-6)


def test_rewriting_a_file_leaves_only_the_new_bytes(tmp_path):
    # a rewritten file holds exactly the new bytes, whatever a longer old file had
    V, F = _box()
    fresh, p = tmp_path / "fresh.stl", tmp_path / "a.stl"
    write_stl(fresh, V[:, ::-1], F[:3])
    write_stl(p, V, np.concatenate([F] * 5))
    write_stl(p, V[:, ::-1], F[:3])
    assert p.read_bytes() == fresh.read_bytes()
    write_stl(p, V, F)
    write_stl(fresh, V, F)
    assert p.read_bytes() == fresh.read_bytes()


def test_read_merges_exact_only(tmp_path):
    # Two triangles sharing an edge; a third corner 1 ulp away must not merge.
    x = np.float32(1.0)
    near = np.nextafter(x, np.float32(2.0))
    V = np.array([[0, 0, 0], [x, 0, 0], [0, 1, 0], [near, 0, 0], [-0.0, 0, 0]], dtype=np.float32)
    F = np.array([[0, 1, 2], [3, 2, 4]])
    p = tmp_path / "t.stl"
    write_stl(p, V, F)
    V2, F2 = read_stl(p)
    assert len(V2) == 4                              # -0.0 merges with 0.0; 1+ulp stays apart
    assert F2[0, 0] == F2[1, 2]


def test_truncated_and_corrupt_files_raise_output_error(tmp_path):
    V, F = _box()
    p = tmp_path / "a.stl"
    write_stl(p, V, F)
    data = p.read_bytes()
    (tmp_path / "short.stl").write_bytes(data[:-7])
    (tmp_path / "tiny.stl").write_bytes(b"solid x\n")
    (tmp_path / "ascii.stl").write_bytes(b"solid x\nfacet normal 0 0 1\n" * 10)
    bad = bytearray(data)
    bad[84 + 12:84 + 16] = np.float32(np.nan).tobytes()
    (tmp_path / "nan.stl").write_bytes(bytes(bad))
    for name in ("short.stl", "tiny.stl", "ascii.stl", "nan.stl", "missing.stl"):
        with pytest.raises(OutputError, match=name.replace(".", r"\.")):
            read_stl(tmp_path / name)


def test_write_rejects_bad_input(tmp_path):
    V, F = _box()
    with pytest.raises(ValueError):
        write_stl(tmp_path / "x.stl", V, F + len(V))
    with pytest.raises(ValueError):
        write_stl(tmp_path / "x.stl", V[:, :2], F)
    with pytest.raises(OutputError):
        write_stl(tmp_path / "no" / "such" / "x.stl", V, F)


def test_empty_mesh_round_trip(tmp_path):
    p = tmp_path / "e.stl"
    write_stl(p, np.zeros((0, 3), np.float32), np.zeros((0, 3), int))
    V, F = read_stl(p)
    assert V.shape == (0, 3) and F.shape == (0, 3)
