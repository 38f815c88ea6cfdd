"""Refabrication: rebuild chosen units of a built folder from its recorded design.

``reprint(out, ids)`` rebuilds only the named units from ``OUT/manifest.json``
(the design and parameters the build recorded), exactly as the build does
(:func:`brickwork.unit.builder.build_unit`, then
:func:`brickwork.export.stl.write_stl`), so each STL comes out byte-identical
to the build's. It writes

* ``OUT/units/<id>.stl`` for each id (each under a temporary name, then
  ``os.replace``: a reader sees the old file or the new one);
* ``OUT/reprint/plate-01.3mf`` (and ``plate-02.3mf``, ... if they do not fit
  one bed): a plate of their own, oriented and packed as the build's plates
  are (:mod:`brickwork.job.plates`), and ``OUT/reprint/reprint.json`` saying
  which ids are on which plate. The ``reprint`` folder is replaced as a whole.

The other units are not rebuilt, and ``manifest.json`` is not changed.
Unknown ids raise DesignError before anything is written, naming the
closest ids of the folder.
"""

from __future__ import annotations

import difflib
import json
import os
import shutil
import uuid
from pathlib import Path

from brickwork.errors import DesignError, OutputError

REPRINT_DIR = "reprint"


def resolve_ids(manifest: dict, ids) -> list[dict]:
    """The manifest entries of ``ids`` (in the order given, duplicates dropped); DesignError
    naming every unknown id and the closest ids of the folder."""
    units = {e["id"]: e for e in manifest["units"]}
    wanted = list(dict.fromkeys(str(i).strip() for i in ids))
    if not wanted:
        raise DesignError("ids", "give at least one unit id to reprint")
    bad = [i for i in wanted if i not in units]
    if bad:
        parts = []
        for i in bad:
            close = difflib.get_close_matches(i.upper(), list(units), n=3, cutoff=0.5)
            parts.append(f"{i!r}" + (f" (closest: {', '.join(close)})" if close else ""))
        first, last = manifest["units"][0]["id"], manifest["units"][-1]["id"]
        raise DesignError("ids", f"no unit {', '.join(parts)} in this folder; its {len(units)} units are "
                                 f"{first} .. {last}; nothing was written")
    return [units[i] for i in wanted]


def reprint(out, ids, progress: bool = False) -> dict:
    """Rebuild the units ``ids`` of the built folder ``out`` (see module docstring).

    Returns {"ids": [...], "files": [unit STL paths], "plates": [plate paths]}.
    """
    from brickwork.export.manifest import read_manifest
    from brickwork.export.stl import write_stl
    from brickwork.job.plates import orient_units, pack, write_plate_files
    from brickwork.lengths import factor
    from brickwork.model import Model
    from brickwork.unit.builder import build_unit

    out = Path(out).absolute()
    mpath = out / "manifest.json"
    if not mpath.is_file():
        raise OutputError(f"{out} is not a brickwork output folder (no manifest.json)")
    manifest = read_manifest(mpath)
    entries = resolve_ids(manifest, ids)
    model = Model.from_manifest(manifest)
    design = model.design
    unit = manifest.get("length_unit", "mm")
    f = factor(unit)

    tmp = out / f".reprint-tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        (tmp / "units").mkdir(parents=True)
        for e in entries:
            u = build_unit(model, int(e["row"]), int(e["column"]))
            if u.id != e["id"]:
                raise DesignError("ids", f"the recorded design gives unit {u.id} at row {e['row']}, column "
                                         f"{e['column']}, but the manifest says {e['id']}; the folder is inconsistent")
            write_stl(tmp / "units" / f"{u.id}.stl", u.vertices, u.faces)
        staged = [dict(e, file=f"units/{e['id']}.stl") for e in entries]
        prints = orient_units(tmp, staged, design.printer, f, model, progress)
        if not all(p.orientation.fits for p in prints):
            from brickwork.job.plates import not_fitting_message

            raise DesignError("ids", not_fitting_message(prints, design.printer))
        placements, method, _ = pack(prints, design.printer)
        plate_ids, transforms = write_plate_files(tmp, REPRINT_DIR, prints, placements, unit, f)
        plates = [f"{REPRINT_DIR}/plate-{k + 1:02d}.3mf" for k in sorted(plate_ids)]
        record = {"ids": [e["id"] for e in entries], "packing": method, "printer": design.printer.name,
                  "plates": [{"file": p, "ids": plate_ids[k]} for p, k in zip(plates, sorted(plate_ids))],
                  "transforms": transforms}
        (tmp / REPRINT_DIR / "reprint.json").write_text(json.dumps(record, indent=1, sort_keys=True) + "\n",
                                                        encoding="utf-8")
        # move into place: each unit file, then the reprint folder as a whole
        (out / "units").mkdir(exist_ok=True)
        for e in entries:
            os.replace(tmp / "units" / f"{e['id']}.stl", out / "units" / f"{e['id']}.stl")
        old = None
        target = out / REPRINT_DIR
        if target.exists():
            old = tmp / "old-reprint"
            os.replace(target, old)
        os.replace(tmp / REPRINT_DIR, target)
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"ids": record["ids"], "files": [out / "units" / f"{i}.stl" for i in record["ids"]],
            "plates": [out / p for p in plates]}
