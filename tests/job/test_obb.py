"""brickwork.job.obb gives trimesh's oriented boxes bit for bit (the print orientation, hence
the plates and the manifest, must not change with the port)."""

from __future__ import annotations

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

from brickwork.job import obb  # noqa: E402


def _same(P):
    try:
        want = trimesh.bounds.oriented_bounds(P)
    except Exception as exc:       # trimesh fails on some inputs: the port must fail alike
        with pytest.raises(type(exc)):
            obb.oriented_bounds(P)
        return
    got = obb.oriented_bounds(P)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def _point_sets():
    rng = np.random.default_rng(3)
    for i in range(60):
        yield f"cloud{i}", rng.normal(size=(int(rng.integers(4, 150)), 3)) * rng.uniform(0.1, 100)
    for i in range(30):
        corners = np.array(np.meshgrid(*[[0.0, 1.0]] * 3)).reshape(3, -1).T * rng.uniform(1, 50, 3)
        if i % 2:
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            corners = corners @ q.T + rng.uniform(-100, 100, 3)
        yield f"box{i}", corners                      # exact ties between faces
        n = int(rng.integers(2, 5))
        grid = np.array(np.meshgrid(*[np.arange(n, dtype=float)] * 3)).reshape(3, -1).T
        yield f"grid{i}", grid * rng.uniform(0.5, 5)  # coplanar points on every face
        near = corners + 0.0
        near[:3] += rng.normal(size=(3, 3)) * 1e-10
        yield f"near{i}", np.vstack([corners, near[:3]])  # hull vertices trimesh merges: trimesh's path


@pytest.mark.parametrize("name,P", list(_point_sets()), ids=lambda x: x if isinstance(x, str) else "")
def test_point_sets_match_trimesh(name, P):
    _same(P)


def test_units_match_trimesh(built):
    from brickwork.export.manifest import read_manifest
    from brickwork.export.stl import read_stl

    out = built("standard-wall")
    for e in read_manifest(out / "manifest.json")["units"]:
        V, _ = read_stl(out / e["file"])
        _same(V)
        _same(V * 25.4)


def test_2d_rectangles_match_trimesh():
    rng = np.random.default_rng(5)
    for _ in range(40):
        P = rng.normal(size=(int(rng.integers(3, 60)), 2)) * rng.uniform(0.1, 100)
        got, want = obb.oriented_bounds_2D(P), trimesh.bounds.oriented_bounds_2D(P)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_flat_points_go_to_trimesh():
    P = np.c_[np.random.default_rng(1).normal(size=(20, 2)), np.zeros(20)]
    _same(P)
