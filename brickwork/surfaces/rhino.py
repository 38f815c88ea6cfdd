"""Complex-curved form read from a Rhino .3dm file (rhino3dm).

Params: ``file`` (absolute Path), optional ``object`` (object name) or
``layer`` (layer name). The file must hold exactly one usable surface among the
selected objects: a NURBS surface, any other untrimmed surface (converted with
``ToNurbsSurface``), an uncapped extrusion or a Brep with exactly one untrimmed
face. openNURBS knot vectors omit the two end knots (count + degree - 1
values); they are added back by repeating the first and the last knot. The
coordinates are converted to mm with the file's ``ModelUnitSystem``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import DesignError
from .nurbs import NurbsSurface, from_arrays

# millimetres per unit, by rhino3dm.UnitSystem name
UNIT_FACTORS = {
    "Angstroms": 1e-7, "Nanometers": 1e-6, "Microns": 1e-3, "Millimeters": 1.0,
    "Centimeters": 10.0, "Decimeters": 100.0, "Meters": 1000.0, "Dekameters": 1e4,
    "Hectometers": 1e5, "Kilometers": 1e6, "Megameters": 1e9, "Gigameters": 1e12,
    "Microinches": 25.4e-6, "Mils": 0.0254, "Inches": 25.4, "Feet": 304.8, "Yards": 914.4,
    "Miles": 1609344.0, "PrinterPoints": 25.4 / 72.0, "PrinterPicas": 25.4 / 6.0,
    "NauticalMiles": 1852000.0, "AstronomicalUnits": 1.495978707e14,
    "LightYears": 9.4607304725808e18, "Parsecs": 3.0856775814913673e19,
}
SHORT_NAMES = {"Millimeters": "mm", "Centimeters": "cm", "Meters": "m", "Inches": "in"}


def unit_of(model) -> tuple[str | None, str, float]:
    """(source_unit short name or None, rhino unit name, mm per file unit)."""
    name = getattr(model.Settings.ModelUnitSystem, "name", str(model.Settings.ModelUnitSystem))
    name = name.split(".")[-1]
    if name in ("None", "Unset"):
        return None, name, 1.0
    if name not in UNIT_FACTORS:
        raise DesignError("form.file", f"the file's unit system {name!r} is not supported; save it in "
                                       "millimetres, centimetres, metres or inches")
    return SHORT_NAMES.get(name), name, UNIT_FACTORS[name]


def _describe(obj, model, what: str) -> str:
    name = obj.Attributes.Name or ""
    layer = _layer_name(model, obj)
    label = f"{what} {name!r}" if name else f"unnamed {what}"
    return f"{label} on layer {layer!r}" if layer else label


def _layer_name(model, obj) -> str:
    idx = obj.Attributes.LayerIndex
    try:
        if 0 <= idx < len(model.Layers):
            return model.Layers[idx].Name or ""
    except Exception:  # pragma: no cover - defensive against odd files
        pass
    return ""


def _classify(geom, rhino3dm):
    """(what, nurbs surface or None, problem or None)."""
    if isinstance(geom, rhino3dm.NurbsSurface):
        return "surface", geom, None
    if isinstance(geom, rhino3dm.Extrusion):
        if geom.IsCappedAtTop or geom.IsCappedAtBottom:
            return "capped extrusion", None, "a capped extrusion is a closed solid, not one surface"
        return "surface", geom.ToNurbsSurface(), None
    if isinstance(geom, rhino3dm.Surface):
        return "surface", geom.ToNurbsSurface(), None
    if isinstance(geom, rhino3dm.Brep):
        nf = len(geom.Faces)
        if nf != 1:
            return f"polysurface with {nf} faces", None, (
                f"a polysurface with {nf} faces; brickwork needs a single untrimmed surface")
        if not geom.IsSurface:
            return "trimmed surface", None, (
                "its face is trimmed; brickwork needs an untrimmed surface (untrim it or rebuild "
                "it with Rhino's Rebuild/ShrinkTrimmedSrf so the trim matches the surface edges)")
        return "surface", geom.Faces[0].UnderlyingSurface().ToNurbsSurface(), None
    return type(geom).__name__.lower(), None, None


def _convert(ns, factor: float) -> NurbsSurface:
    p = ns.OrderU - 1
    q = ns.OrderV - 1
    pts = ns.Points
    nu, nv = pts.CountU, pts.CountV
    hom = np.array([[(c.X, c.Y, c.Z, c.W) for c in (pts[i, j] for j in range(nv))] for i in range(nu)],
                   dtype=float).reshape(nu, nv, 4)
    if ns.IsRational:
        w = hom[..., 3]
        xyz = hom[..., :3] / np.where(w == 0, 1.0, w)[..., None]
    else:
        w = np.ones((nu, nv))
        xyz = hom[..., :3]
    ku = list(ns.KnotsU)
    kv = list(ns.KnotsV)
    ku = [ku[0]] + ku + [ku[-1]]
    kv = [kv[0]] + kv + [kv[-1]]
    try:
        return from_arrays(p, q, xyz * factor, w, ku, kv)
    except DesignError as e:
        raise DesignError("form.file", f"the surface in the file is not a valid NURBS surface: "
                                       f"{e.key}: {e.message}") from None


def load(params: dict):
    """(NurbsSurface in mm, source_unit, unit name, factor)."""
    import rhino3dm

    raw = params.get("file")
    if raw is None:
        raise DesignError("form.file", "is required for a surface read from a file")
    path = Path(raw)
    if not path.is_file():
        raise DesignError("form.file", f"file not found: {path}; give the path of a Rhino .3dm file")
    model = rhino3dm.File3dm.Read(str(path))
    if model is None:
        raise DesignError("form.file", f"{path} cannot be read as a Rhino .3dm file (corrupt or not a .3dm)")
    source_unit, unit_name, factor = unit_of(model)
    obj_name = params.get("object")
    layer = params.get("layer")
    if obj_name is not None and layer is not None:
        raise DesignError("form.object", "give either object or layer, not both")
    sel_key = "form.object" if obj_name is not None else "form.layer" if layer is not None else "form.file"
    found = []        # descriptions of everything selected
    usable = []
    problems = []
    for obj in model.Objects:
        if obj_name is not None and (obj.Attributes.Name or "") != str(obj_name):
            continue
        if layer is not None and _layer_name(model, obj) != str(layer):
            continue
        what, ns, problem = _classify(obj.Geometry, rhino3dm)
        desc = _describe(obj, model, what)
        found.append(desc)
        if ns is not None:
            usable.append((desc, ns))
        elif problem:
            problems.append(f"{desc}: {problem}")
    where = (f"object named {obj_name!r}" if obj_name is not None
             else f"layer {layer!r}" if layer is not None else str(path))
    if len(usable) == 1:
        return _convert(usable[0][1], factor), source_unit, unit_name, factor
    listing = "; ".join(found) if found else "nothing"
    if not usable:
        extra = (" (" + "; ".join(problems) + ")") if problems else ""
        raise DesignError(sel_key, f"no usable surface in {where}{extra}; found: {listing}. "
                                   "Expected exactly one untrimmed NURBS surface")
    hint = "" if sel_key != "form.file" else "; pick one with form.object (name) or form.layer"
    raise DesignError(sel_key, f"{len(usable)} surfaces in {where}, expected exactly one; found: "
                               f"{listing}{hint}")


def from_params(params: dict):
    surf, source_unit, unit_name, factor = load(params)
    surf.source_unit_name = unit_name
    surf.source_scale = factor
    return surf, "form.file", "nurbs", source_unit
