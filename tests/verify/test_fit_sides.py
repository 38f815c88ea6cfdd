"""Which side of a tab each triangle belongs to (brickwork.verify.fit.classify_sides), on skewed
grids and for every insertion angle, and the real design where the old rule lost a side."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from brickwork.verify.fit import SIDES, classify_sides, interface_frames

DESIGN = Path(__file__).resolve().parents[1] / "designs" / "fit-no-face-two-curves-01.toml"


def _rot(theta):
    """Unit vector at angle theta (rad) from x in the x-y plane (the surface's tangent plane)."""
    return np.array([np.cos(theta), np.sin(theta), 0.0])


def _classify(n, a, b, t, across):
    n = np.atleast_2d(n) / np.linalg.norm(np.atleast_2d(n), axis=1, keepdims=True)
    k = len(n)
    return [SIDES[i] if i >= 0 else "cut" for i in classify_sides(
        n, *(np.broadcast_to(x, (k, 3)) for x in (a, b, t, across)))]


@pytest.mark.parametrize("skew_deg", [20, 41, 60, 90, 120, 160])
def test_sides_on_a_skewed_grid_for_every_insertion_angle(skew_deg):
    """Frame: edge a = x, thickness t = z, b = y (perpendicular to the edge), the lattice's
    isocurve across the edge at ``skew_deg`` from the edge. A tab's ends contain the thickness
    and the isocurve (a tab that slides in along the edge) or the insertion path (a planar joint,
    path at most 45.6 deg from b); its tip contains the edge; the cut faces back (-b)."""
    a, b, t = np.eye(3)
    across = _rot(np.radians(skew_deg))
    perp = np.cross(across, t)                       # normal of a face containing t and the isocurve
    perp *= np.sign(perp @ a)
    assert _classify([perp, -perp], a, b, t, across) == ["a+", "a-"]
    # tip, cut, thickness faces, and small facet errors (3 deg) on each
    for err in (0.0, np.radians(3), -np.radians(3)):
        tip = _rot(np.pi / 2 + err)
        assert _classify([tip, -tip], a, b, t, across) == ["b+", "cut"]
        assert _classify([t + 0.05 * tip, -t + 0.05 * a], a, b, t, across) == ["t+", "t-"]
        e = np.array([[np.cos(err), 0, np.sin(err)], [0, 1, 0], [-np.sin(err), 0, np.cos(err)]])
        assert _classify([e @ perp, e @ -perp], a, b, t, across) == ["a+", "a-"]
    # planar joints: the ends contain the insertion path s, |cos(s, a)| <= 0.7
    for phi in np.radians(np.linspace(45.6, 134.4, 41)):
        s = _rot(phi)
        m = np.cross(s, t)
        m *= np.sign(m @ a)
        assert _classify([m, -m], a, b, t, across) == ["a+", "a-"], np.degrees(phi)


def test_interface_frames_follow_a_skewed_lattice():
    """A flat parallelogram cell (edge along x, isocurves at 41 deg from it): ``across`` is the
    isocurve, ``b`` is perpendicular to the edge, both into the cell."""
    skew = np.radians(41.0)
    u = np.linspace(0.0, 30.0, 7)
    v = np.linspace(0.0, 80.0, 5) ** 1.3 / 80.0 ** 0.3          # uneven steps across
    P = u[:, None, None] * np.array([1.0, 0, 0]) + v[None, :, None] * _rot(skew)
    lat = np.stack([P, P + [0.0, 0.0, 8.0]], axis=2)            # (u, v, t, 3)
    mid, a, b, t, across = interface_frames(lat, "top")
    assert np.allclose(mid[:, 2], 4.0) and np.allclose(a, [1, 0, 0]) and np.allclose(t, [0, 0, 1])
    assert np.allclose(b, [0, 1, 0]) and np.allclose(across, _rot(skew))
    # the right side of the same cell: the edge is the isocurve, "across" runs along u
    mid, a, b, t, across = interface_frames(lat, "right")
    assert np.allclose(a, _rot(skew)) and np.allclose(across, [1, 0, 0])
    assert np.allclose(np.abs(b @ np.cross(t[0], a[0])), 1.0) and np.all(b @ [1.0, 0, 0] > 0)


def test_two_curves_design_ends_measured_at_the_tolerance(tmp_path):
    """tests/designs/fit-no-face-two-curves-01.toml: the top joint B2->C2 runs along an edge 41-48
    degrees from the isocurves across it (a two-curves wall with a wavy top). The rule that
    compared only with the perpendicular b read the tab's a- end (which contains the vertical
    isocurve) as its tip, and the check failed with 'a- has no face'. Its a- end is 0.15 mm from
    the notch wall, measured here independently by manifold3d on a 1 mm slice of the tab."""
    from brickwork.cli.main import main
    from brickwork.unit import connectors

    out = tmp_path / "out"
    assert main(["build", str(DESIGN), "-o", str(out), "--no-progress"]) == 0
    report = json.loads((out / "check.json").read_text())
    fit = report["figures"]["fit"]
    joint = fit["joints"]["B2->C2"]
    tol = fit["expected_clearance"]
    assert joint["ok"] and sorted(joint["clearance"]) == sorted(SIDES)
    for side, c in joint["clearance"].items():
        assert c is None and side in joint["entry"] or 0.97 * tol <= c <= 1.03 * tol, (side, c)
    a_minus = joint["clearance"]["a-"]
    assert a_minus == pytest.approx(tol, rel=0.01)

    # independent figure: manifold3d's min_gap to C2 of the part of B2's tab within 1 mm of its a-
    # end, kept 0.5 mm clear of the interface, its tip and its thickness faces (so only the a- end
    # faces C2)
    from brickwork.verify.check import _rebuild_model
    from brickwork.verify.solids import load_units, to_manifold

    manifest = json.loads((out / "manifest.json").read_text())
    model = _rebuild_model(manifest)
    j = connectors.joint(model, "top", 1, 1)
    (r0, r1), (e0, e1) = j.tab[0]                                    # section 0: (root, end) x (t0, t1)
    along = j.tab[1].mean(axis=(0, 1)) - j.tab[0].mean(axis=(0, 1))
    n = np.cross(e0 - r0, r1 - r0)
    n *= -np.sign(n @ along) / np.linalg.norm(n)                     # outward at the a- end
    eb, et = e0 - r0, r1 - r0
    lb, lt = np.linalg.norm(eb), np.linalg.norm(et)
    eb, et = eb / lb, et / lt
    bp = np.cross(et, along)                                         # across the edge, into C2
    bp *= np.sign(bp @ eb) / np.linalg.norm(bp)
    root, p = connectors.tab_root(model), connectors.protrusion(model)
    units = load_units(out, manifest["units"], 25.4, False)          # the design is in inches
    b2, c2 = (to_manifold(units[k].V, units[k].F) for k in ("B2", "C2"))
    tab = b2
    off = float(np.max(j.tab[0].reshape(-1, 3) @ n))
    for normal, offset in [(n, off - 1.0), (bp, bp @ r0 + root + 0.5), (-bp, -(bp @ r0 + root + p - 0.5)),
                           (et, et @ r0 + 0.5), (-et, -(et @ r0 + lt - 0.5))]:
        tab = tab.trim_by_plane(list(map(float, normal)), float(offset))
    assert tab.volume() > 10.0                                       # mm^3: a real slab of the tab
    gap = tab.min_gap(c2, 3 * tol)
    assert 0.97 * tol <= gap <= 1.03 * tol
    # the check's a- figure is the least over the whole end (edges included): at most the slab's,
    # at least the least gap of the whole tab (the tabs family's figure)
    assert report["figures"]["tabs"]["min_clearance"] - 1e-6 <= a_minus <= gap + 1e-6
