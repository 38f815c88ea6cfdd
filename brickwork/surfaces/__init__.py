"""Design surfaces: ``make_surface(form) -> Surface`` on the unit square, in mm.

Kinds (``form.kind``): "rectangle", "quad" (corners or edges), "two-curves",
"surface" (inline NURBS, or a Rhino .3dm ``file``). Every surface returned is
validated (finite, non-degenerate, unfolded), reoriented as the design asks
(swap_uv, reverse_u, reverse_v), has ``closed_u`` set when it wraps in u, and
carries ``source_unit`` (the .3dm file's unit: "mm", "cm", "m", "in" or None).
"""

from __future__ import annotations

from ..errors import DesignError
from .base import Reoriented, Surface
from .validate import finalize, max_offset_thickness

KINDS = ("rectangle", "quad", "two-curves", "surface")
_ALIASES = {"two_curves": "two-curves", "nurbs": "surface", "rhino": "surface"}


def make_surface(form) -> Surface:
    """The validated :class:`Surface` for a :class:`~brickwork.design.model.FormSpec`.

    Raises :class:`~brickwork.errors.DesignError` naming the offending key.
    """
    kind = _ALIASES.get(form.kind, form.kind)
    params = dict(form.params or {})
    source_unit = None
    extra = {}
    if kind == "rectangle":
        from .rectangle import RectangleSurface

        surf = RectangleSurface.from_params(params)
        key, mkind = "form", "rectangle"
    elif kind == "quad":
        from . import quad

        surf, key, mkind = quad.from_params(params)
    elif kind == "two-curves":
        from . import two_curves

        surf, key, mkind = two_curves.from_params(params)
    elif kind == "surface":
        if params.get("file") is not None or form.kind == "rhino":
            from . import rhino

            surf, key, mkind, source_unit = rhino.from_params(params)
            extra = {"source_unit_name": surf.source_unit_name, "source_scale": surf.source_scale}
        else:
            from . import nurbs

            surf, key, mkind = nurbs.from_params(params)
    else:
        raise DesignError("form.kind", f"unknown form kind {form.kind!r}; expected one of "
                                       + ", ".join(repr(k) for k in KINDS))
    surf.kind = kind
    out = finalize(surf, form, key, mkind, source_unit=source_unit)
    for name, value in extra.items():
        setattr(out, name, value)
    return out


__all__ = ["KINDS", "Reoriented", "Surface", "make_surface", "max_offset_thickness"]
