import numpy as np
import pytest

rhino3dm = pytest.importorskip("rhino3dm")

from brickwork.design.model import FormSpec  # noqa: E402
from brickwork.errors import DesignError  # noqa: E402
from brickwork.surfaces import make_surface  # noqa: E402


def random_nurbs(seed=0, du=3, dv=2, nu=6, nv=5, dom_u=(2.0, 7.0), dom_v=(-1.0, 0.5), rational=True):
    """A random, well-behaved NURBS surface (rhino3dm), non-uniform clamped knots, random weights."""
    rng = np.random.default_rng(seed)
    s = rhino3dm.NurbsSurface.Create(3, rational, du + 1, dv + 1, nu, nv)

    def knots(n, d, dom):
        inner = np.sort(rng.uniform(dom[0], dom[1], n - d - 1))
        full = np.concatenate([[dom[0]] * (d + 1), inner, [dom[1]] * (d + 1)])
        return full[1:-1]          # openNURBS omits the two end knots

    ku, kv = knots(nu, du, dom_u), knots(nv, dv, dom_v)
    assert len(s.KnotsU) == len(ku) and len(s.KnotsV) == len(kv)
    for i, k in enumerate(ku):
        s.KnotsU[i] = float(k)
    for i, k in enumerate(kv):
        s.KnotsV[i] = float(k)
    for i in range(nu):
        for j in range(nv):
            x, y = 100.0 * i, 80.0 * j
            z = 30.0 * np.sin(i) * np.cos(j) + rng.uniform(-5, 5)
            w = rng.uniform(0.5, 2.0) if rational else 1.0
            s.Points[i, j] = rhino3dm.Point4d(x * w, y * w, z * w, w)
    assert s.IsValid
    return s


def write(tmp_path, items, unit=None, name="model.3dm"):
    f = rhino3dm.File3dm()
    if unit is not None:
        f.Settings.ModelUnitSystem = unit
    names = {}
    for geom, obj_name, layer in items:
        if layer not in names:
            lay = rhino3dm.Layer()
            lay.Name = layer
            names[layer] = f.Layers.Add(lay)
        attrs = rhino3dm.ObjectAttributes()
        attrs.Name = obj_name
        attrs.LayerIndex = names[layer]
        if isinstance(geom, rhino3dm.Brep):
            f.Objects.AddBrep(geom, attrs)
        elif isinstance(geom, rhino3dm.Curve):
            f.Objects.AddCurve(geom, attrs)
        else:
            f.Objects.AddSurface(geom, attrs)
    path = tmp_path / name
    assert f.Write(str(path), 0)
    return path


def _rhino_points(ns, u, v):
    (a, b), (c, d) = (ns.Domain(0).T0, ns.Domain(0).T1), (ns.Domain(1).T0, ns.Domain(1).T1)
    out = []
    for x, y in zip(u, v):
        p = ns.PointAt(a + x * (b - a), c + y * (d - c))
        out.append((p.X, p.Y, p.Z))
    return np.array(out)


def test_matches_rhino_point_at(tmp_path, fdcheck):
    ns = random_nurbs()
    path = write(tmp_path, [(ns, "wall", "Default")], unit=rhino3dm.UnitSystem.Millimeters)
    s = make_surface(FormSpec("surface", {"file": path}))
    assert s.source_unit == "mm" and s.kind == "surface" and not s.closed_u
    rng = np.random.default_rng(5)
    u, v = rng.uniform(0, 1, 200), rng.uniform(0, 1, 200)
    u[:4], v[:4] = [0, 1, 1, 0], [0, 0, 1, 1]
    np.testing.assert_allclose(s.evaluate(u, v), _rhino_points(ns, u, v), rtol=0, atol=1e-9)
    fdcheck(s)
    # the same data given inline (full knot vectors, Euclidean points + weights) evaluates the same
    kun = list(ns.KnotsU)
    kvn = list(ns.KnotsV)
    pts = tuple(tuple((p.X / p.W, p.Y / p.W, p.Z / p.W, p.W) for p in (ns.Points[i, j] for j in range(5)))
                for i in range(6))
    inline = {"degree_u": 3, "degree_v": 2, "points": pts,
              "knots_u": tuple([kun[0]] + kun + [kun[-1]]), "knots_v": tuple([kvn[0]] + kvn + [kvn[-1]])}
    t = make_surface(FormSpec("surface", inline))
    np.testing.assert_allclose(t.evaluate(u, v), s.evaluate(u, v), atol=1e-9)


def test_units_and_selection(tmp_path):
    a = random_nurbs(1, rational=False)
    b = random_nurbs(2)
    path = write(tmp_path, [(a, "first", "Walls"), (b, "second", "Shells")], unit=rhino3dm.UnitSystem.Centimeters)
    u, v = np.linspace(0, 1, 7), np.linspace(1, 0, 7)
    s1 = make_surface(FormSpec("surface", {"file": path, "object": "first"}))
    assert s1.source_unit == "cm"
    np.testing.assert_allclose(s1.evaluate(u, v), 10.0 * _rhino_points(a, u, v), atol=1e-8)
    s2 = make_surface(FormSpec("surface", {"file": path, "layer": "Shells"}, swap_uv=True))
    assert s2.source_unit == "cm"
    np.testing.assert_allclose(s2.evaluate(v, u), 10.0 * _rhino_points(b, u, v), atol=1e-8)
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": path}))
    assert e.value.key == "form.file"
    assert "2 surfaces" in e.value.message and "'first'" in e.value.message and "'second'" in e.value.message
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": path, "object": "third"}))
    assert e.value.key == "form.object"
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": path, "layer": "Nope"}))
    assert e.value.key == "form.layer"


def test_inches_brep_and_plane_surface(tmp_path):
    ns = random_nurbs(3)
    brep = rhino3dm.Brep.CreateFromSurface(ns)
    circle = rhino3dm.Circle(rhino3dm.Point3d(0, 0, 0), 5.0).ToNurbsCurve()
    path = write(tmp_path, [(brep, "b", "L"), (circle, "c", "L")], unit=rhino3dm.UnitSystem.Inches)
    s = make_surface(FormSpec("surface", {"file": path}))
    assert s.source_unit == "in"
    u = np.linspace(0, 1, 5)
    np.testing.assert_allclose(s.evaluate(u, u), 25.4 * _rhino_points(ns, u, u), atol=1e-8)
    plane = rhino3dm.PlaneSurface(rhino3dm.Plane.WorldXY(), rhino3dm.Interval(0, 10), rhino3dm.Interval(0, 5))
    path = write(tmp_path, [(plane, "p", "L")], unit=rhino3dm.UnitSystem.Meters, name="plane.3dm")
    s = make_surface(FormSpec("surface", {"file": path}))
    assert s.source_unit == "m"
    np.testing.assert_allclose(s.evaluate(1.0, 1.0), (10000.0, 5000.0, 0.0), atol=1e-6)


def test_trimmed_and_empty(tmp_path):
    circle = rhino3dm.Circle(rhino3dm.Point3d(0, 0, 0), 5.0).ToNurbsCurve()
    trimmed = rhino3dm.Brep.CreateTrimmedPlane(rhino3dm.Plane.WorldXY(), circle)
    path = write(tmp_path, [(trimmed, "disc", "L")])
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": path}))
    assert e.value.key == "form.file" and "trimmed" in e.value.message
    path = write(tmp_path, [(circle, "c", "L")], name="curve.3dm")
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": path}))
    assert e.value.key == "form.file" and "no usable surface" in e.value.message


def test_missing_and_corrupt_file(tmp_path):
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": tmp_path / "nope.3dm"}))
    assert e.value.key == "form.file" and "not found" in e.value.message
    bad = tmp_path / "bad.3dm"
    bad.write_bytes(b"this is not a rhino file" * 20)
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", {"file": bad}))
    assert e.value.key == "form.file" and "cannot be read" in e.value.message


def test_full_cylinder_from_rhino_closed(tmp_path):
    cyl = rhino3dm.NurbsSurface.CreateFromCylinder(
        rhino3dm.Cylinder(rhino3dm.Circle(rhino3dm.Point3d(0, 0, 0), 40.0), 120.0))
    path = write(tmp_path, [(cyl, "cyl", "L")])
    s = make_surface(FormSpec("surface", {"file": path}))
    assert s.closed_u        # rhino3dm puts the circle in u
    p = s.evaluate(np.linspace(0, 1, 50), 0.5)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), 40.0, atol=1e-9)
