"""Fit-test coupon: one mating pair of small units per tolerance, on one plate.

``write_coupon(out, printer, tolerances_mm)`` builds, for each tolerance, a
flat ``rectangle`` design of 1 row x 2 columns (cells of ``CELL_MM``, thickness
``THICKNESS_MM``, no void): unit A1 carries the right tab, A2 the notch that
receives it. Each pair is an ordinary build (:func:`brickwork.pipeline.build`,
checked by ``brickwork check`` before it is kept), with that tolerance and the
printer's profile, and its label (``unit.label_text``) is the tolerance value
instead of the id. ``out`` receives

* ``pairs/T<value>/`` - the pair's build folder (manifest, units, plate, ``check.json``);
* ``units/T<value>-A1.stl``, ``units/T<value>-A2.stl`` - copies of the pair's units;
* ``coupon.3mf`` - every piece on one plate (oriented and packed as the build's plates);
* ``coupon.json`` - tolerance -> files, and each pair's measured clearance.

Everything is written in a temporary folder and swapped into place.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from brickwork.errors import DesignError

CELL_MM = (40.0, 20.0)         # length x height of each unit of a pair
THICKNESS_MM = 10.0
DEFAULT_TOLERANCES_MM = (0.1, 0.15, 0.2, 0.3)
COUPON_FILE = "coupon.3mf"
INDEX_FILE = "coupon.json"
KEY = "--tolerances"


def parse_tolerances(text: str, unit: str = "mm") -> list[tuple[str, float]]:
    """``"0.1,0.15"`` -> [(label, mm)], in the order given; DesignError naming --tolerances."""
    from brickwork.lengths import FACTORS
    from brickwork.pipeline import MIN_TOLERANCE_MM

    if unit not in FACTORS:
        raise DesignError("--units", f"unknown length unit {unit!r}; accepted: {', '.join(FACTORS)}")
    f = FACTORS[unit]
    items = [t.strip() for t in str(text).split(",")]
    if not any(items):
        raise DesignError(KEY, "give one or more comma-separated clearances, e.g. 0.1,0.15,0.2")
    out, seen = [], set()
    for t in items:
        try:
            v = float(t)
        except ValueError:
            raise DesignError(KEY, f"expected comma-separated numbers ({unit}), got {t!r} in {text!r}") from None
        if not np.isfinite(v) or v <= 0:
            raise DesignError(KEY, f"each clearance must be a positive number of {unit}, got {t!r}")
        mm = v * f
        if mm < MIN_TOLERANCE_MM:
            raise DesignError(KEY, f"{t} {unit} is below the least clearance brickwork can make and verify, "
                                   f"{MIN_TOLERANCE_MM / f:g} {unit} ({MIN_TOLERANCE_MM:g} mm)")
        label = f"{v:g}"
        if label in seen:
            raise DesignError(KEY, f"{t} is given twice")
        seen.add(label)
        out.append((label, mm))
    return out


def pair_design(printer: str, tolerance_mm: float, label: str):
    """The 1 x 2 design of one pair (lengths in mm), engraved with ``label``."""
    from brickwork.design.schema import design_from_raw

    length, height = CELL_MM
    raw = {
        "name": f"coupon {label}",
        "units": "mm",
        "form": {"kind": "rectangle", "length": 2 * length, "height": height, "origin": [0, 0, 0]},
        "grid": {"rows": 1, "columns": 2},
        "unit": {"thickness": THICKNESS_MM, "void": False, "label": "back", "label_text": label},
        "connectors": {"tolerance": tolerance_mm},
        "printer": {"profile": printer},
    }
    try:
        return design_from_raw(raw, None)
    except DesignError as exc:
        if exc.key.startswith("connectors.tolerance"):
            raise DesignError(KEY, f"{label}: {exc.message}") from None
        if exc.key == "printer.profile":
            raise DesignError("--printer", exc.message) from None
        raise


def _fit_summary(check: dict) -> dict | None:
    """The pair's measured side clearances (mm) from its check report."""
    fit = check.get("figures", {}).get("fit")
    if not fit:
        return None
    return {k: fit.get(k) for k in ("ok", "expected_clearance", "min_side_clearance", "max_side_clearance",
                                    "sides_measured")}


def write_coupon(out, printer: str, tolerances, unit: str = "mm") -> dict:
    """Write the coupon folder ``out`` (see module docstring); returns the index written."""
    from brickwork import pipeline
    from brickwork.export.manifest import read_manifest
    from brickwork.export.stl import read_stl
    from brickwork.job.plates import orient_units, pack, plate_transform, rounded_transform
    from brickwork.job.threemf import write_3mf
    from brickwork.model import Model

    designs = [(label, mm, pair_design(printer, mm, label)) for label, mm in tolerances]   # all checked first
    out = Path(out)
    tmp = pipeline._prepare(out)
    try:
        prints, index = [], []
        for label, mm, design in designs:
            name = f"T{label}"
            folder = tmp / "pairs" / name
            pipeline.build(design, folder, workers=1, verify=True, skip=frozenset({"rhino", "glb", "guide"}))
            manifest = read_manifest(folder / "manifest.json")
            check = json.loads((folder / "check.json").read_text(encoding="utf-8"))
            files = []
            for e in manifest["units"]:
                dst = f"units/{name}-{e['id']}.stl"
                shutil.copyfile(folder / e["file"], tmp / dst)
                files.append(dst)
            model = Model.from_manifest(manifest)
            entries = [dict(e, id=f"{name}-{e['id']}", file=dst) for e, dst in zip(manifest["units"], files)]
            prints += orient_units(tmp, entries, design.printer, 1.0, model)
            index.append({"tolerance": float(label), "tolerance_mm": mm, "label": label, "files": files,
                          "pair": f"pairs/{name}", "tab": files[0], "notch": files[1],
                          "labelled": all(e.get("labelled") for e in manifest["units"]),
                          "check_ok": bool(check.get("ok")), "fit": _fit_summary(check)})
        p0 = designs[0][2].printer
        placements, method, _ = pack(prints, p0)
        if max(pl.plate for pl in placements) > 0:
            raise DesignError(KEY, f"{len(designs)} pairs do not fit one plate of {p0.name}; give fewer tolerances")
        mats = []
        for p, pl in zip(prints, placements):
            A, b = plate_transform(p.orientation, pl)
            T = np.asarray(rounded_transform(A, b, 1.0))
            mats.append((T[:, :3], T[:, 3]))

        def meshes():
            for p in prints:
                V, F = read_stl(tmp / p.file)
                yield p.id, V.astype(np.float32), F

        write_3mf(tmp / COUPON_FILE, meshes(), mats, "mm")
        doc = {"printer": p0.name, "unit": unit, "length_unit": "mm", "plate": COUPON_FILE, "packing": method,
               "cell_mm": list(CELL_MM), "thickness_mm": THICKNESS_MM, "tolerances": index}
        (tmp / INDEX_FILE).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        pipeline._swap(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return doc
