"""The print job: each unit's print orientation, its plate and its place on it.

``write_plates(out, model, design)`` is the "plates" deliverable
(``brickwork.deliverables.WRITERS``). From the written folder it reads each
unit's STL once to orient it (:mod:`brickwork.job.orientation`), checks the
unit fits the printer's bed (a unit that does not stops the build with a
DesignError naming it and the smallest grid that would fit), packs the units
onto plates (:mod:`brickwork.job.packing`: 2D on the bed for FDM, resin and
concrete, 3D in the build volume for powder), writes
``plates/plate-01.3mf``, ... (reading each STL a second time, one at a time,
unless :func:`brickwork.export.folder.keeping_unit_meshes` keeps the first read)
and records everything in ``manifest.json``:

* per unit, ``"print"``: ``plate`` (1-based), ``plate_file``, ``transform``
  (3 x 4 rows ``[A | b]``: plate point = A @ STL point + b, in the manifest's
  length unit), ``position`` and ``size`` of its box on the plate,
  ``bed_margin`` (least room left to the bed's sides in its print orientation)
  and ``orientation`` (``method``, ``face``, ``why``);
* at the top, ``"plates"``: count, lower bound, bed, spacing, packing and the
  files with their unit ids.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brickwork.errors import DesignError
from brickwork.export.manifest import read_manifest, round_sig, write_manifest
from brickwork.export.folder import read_unit_mesh
from brickwork.job.orientation import Orientation, orient, unit_frame
from brickwork.job.packing import lower_bound, pack_2d, pack_3d, plate_count
from brickwork.job.threemf import write_3mf
from brickwork.lengths import factor

PLATES_DIR = "plates"
QUARTER = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class UnitPrint:
    """A unit's print data (mm): orientation and, once packed, its plate transform."""

    id: str
    row: int
    column: int
    file: str
    orientation: Orientation


def plate_name(k: int) -> str:
    """File name of plate ``k`` (1-based): plate-01.3mf, ..., plate-100.3mf."""
    return f"plate-{k:02d}.3mf"


def orient_units(out: Path, entries, printer, mm_per_unit: float, model=None, progress: bool = False,
                 workers: int = 1):
    """UnitPrint of each manifest entry (reads each STL once), on ``workers`` processes."""
    from tqdm import tqdm

    from brickwork.job.pool import fork_map

    def one(e):
        V, F = read_unit_mesh(Path(out) / e["file"])
        frame = unit_frame(model, int(e["row"]), int(e["column"])) if model is not None else None
        o = orient(V * mm_per_unit, F, printer, frame)
        return UnitPrint(e["id"], int(e["row"]), int(e["column"]), e["file"], o)

    if workers > 1:
        import scipy.spatial  # noqa: F401  (the hulls' qhull: imported once, here, not in every worker)

        return fork_map(one, entries, workers)
    return [one(e) for e in tqdm(entries, desc="orienting", unit="unit", disable=not progress, leave=False)]


def not_fitting_message(prints, printer, suggestion: str = "") -> str:
    bad = sorted((p for p in prints if not p.orientation.fits), key=lambda p: p.orientation.margin)
    shown = ", ".join(f"{p.id} ({' x '.join(f'{x:.1f}' for x in np.sort(p.orientation.extents)[::-1])} mm)"
                      for p in bad[:5])
    more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
    bed = " x ".join(f"{b:g}" for b in printer.bed)
    return (f"{len(bad)} unit(s) do not fit the bed of {printer.name} ({bed} mm) in any print orientation: "
            f"{shown}{more}" + (f"; {suggestion}" if suggestion else ""))


def pack(prints, printer):
    """Placements of the oriented units and the packing's name, by technology."""
    sizes = [tuple(p.orientation.extents) for p in prints]
    if printer.technology == "powder":
        return pack_3d(sizes, printer.bed, printer.spacing), "3d-layers", True
    return pack_2d(sizes, printer.bed, printer.spacing), "2d-maxrects", False


def plate_transform(o: Orientation, placement) -> tuple[np.ndarray, np.ndarray]:
    """(A, b_mm) taking a unit's own coordinates (mm) to the plate (mm)."""
    A = np.asarray(o.rotation, dtype=np.float64)
    b = np.asarray(o.offset, dtype=np.float64)
    if placement.turned:
        A = QUARTER @ A
        b = QUARTER @ b + np.array([o.extents[1], 0.0, 0.0])
    return A, b + np.asarray(placement.position, dtype=np.float64)


def rounded_transform(A, b_mm, mm_per_unit: float) -> list[list[float]]:
    """The 3 x 4 ``[A | b]`` in the length unit, rounded as the manifest and the 3MF write it."""
    return [[round_sig(float(A[i, j])) for j in range(3)] + [round_sig(float(b_mm[i]) / mm_per_unit)]
            for i in range(3)]


def write_plate_files(out: Path, folder: str, prints, placements, unit: str, mm_per_unit: float,
                      workers: int = 1):
    """Write ``out/folder/plate-NN.3mf`` (plates on ``workers`` processes); returns
    {plate index: [ids]} and the transforms by id."""
    from brickwork.job.pool import fork_map, run_job

    ids, transforms, jobs = plate_file_jobs(out, folder, prints, placements, unit, mm_per_unit)
    fork_map(run_job, [job for _, job in jobs], workers, chunks_per_worker=len(jobs))
    return ids, transforms


def plate_file_jobs(out: Path, folder: str, prints, placements, unit: str, mm_per_unit: float):
    """What :func:`write_plate_files` does, left to run: ``(ids, transforms, jobs)`` with ``jobs``
    a list of ``(units, job)``, one per plate, the largest first; ``job()`` writes the plate's
    file (in any process: the jobs are independent)."""
    transforms = {}
    by_plate: dict[int, list[int]] = {}
    for i, (p, pl) in enumerate(zip(prints, placements)):
        A, b = plate_transform(p.orientation, pl)
        transforms[p.id] = rounded_transform(A, b, mm_per_unit)
        by_plate.setdefault(pl.plate, []).append(i)
    target = Path(out) / folder
    target.mkdir(parents=True, exist_ok=True)

    def plate(k):
        members = by_plate[k]

        def meshes():
            for i in members:
                V, F = read_unit_mesh(Path(out) / prints[i].file)
                yield prints[i].id, V.astype(np.float32), F

        mats = []
        for i in members:
            T = np.asarray(transforms[prints[i].id])
            mats.append((T[:, :3], T[:, 3]))
        hint = sum((Path(out) / prints[i].file).stat().st_size for i in members) * 3
        write_3mf(target / plate_name(k + 1), meshes(), mats, unit, size_hint=hint)
        return k

    # the largest plates first, so that no worker is left with a big one at the end
    order = sorted(by_plate, key=lambda k: (-len(by_plate[k]), k))
    jobs = [(len(by_plate[k]), functools.partial(plate, k)) for k in order]
    ids = {k: [prints[i].id for i in by_plate[k]] for k in sorted(by_plate)}
    return ids, transforms, jobs


def plan_summary(prints, placements, printer, method, three_d, mm_per_unit, folder, ids):
    sizes = [tuple(p.orientation.extents) for p in prints]
    n = plate_count(placements)
    return {
        "count": n,
        "lower_bound": lower_bound(sizes, printer.bed, three_d, printer.spacing),
        "lower_bound_rule": ("ceil(sum of (box + spacing) volumes / (bed + spacing) volume)" if three_d else
                             "ceil(sum of (footprint + spacing) areas / (bed + spacing) area)"),
        "packing": method,
        "printer": printer.name,
        "technology": printer.technology,
        "bed": [b / mm_per_unit for b in printer.bed],
        "spacing": printer.spacing / mm_per_unit,
        "files": [{"file": f"{folder}/{plate_name(k + 1)}", "units": len(ids[k]), "ids": ids[k]}
                  for k in sorted(ids)],
    }


def print_entry(p: UnitPrint, pl, transform, mm_per_unit: float, folder: str, bed) -> dict:
    o = p.orientation
    # the margin as placed (a quarter turn on the plate swaps the footprint's sides)
    margin = float(np.min(np.asarray(bed, dtype=np.float64) - np.asarray(pl.size, dtype=np.float64)))
    return {
        "plate": pl.plate + 1,
        "plate_file": f"{folder}/{plate_name(pl.plate + 1)}",
        "transform": transform,
        "position": [x / mm_per_unit for x in pl.position],
        "size": [x / mm_per_unit for x in pl.size],
        "bed_margin": margin / mm_per_unit,
        "orientation": {"method": o.method, "face": o.face, "why": o.why},
    }


def write_plates(out, model, design, progress: bool = False, workers: int = 1) -> dict:
    """The "plates" deliverable (see module docstring); returns the manifest's "plates" dict.
    Orientation and the plate files run on ``workers`` processes (the same bytes for any number)."""
    from brickwork.job.pool import fork_map, run_job

    summary, jobs = plan_plates(out, model, design, progress, workers)
    fork_map(run_job, [job for _, job in jobs], workers, chunks_per_worker=len(jobs))
    return summary


def plan_plates(out, model, design, progress: bool = False, workers: int = 1):
    """:func:`write_plates` but for the plate files: orients (on ``workers`` processes) and packs
    the units and records it all in ``manifest.json``; returns the "plates" dict and the jobs
    that write the plate files (see :func:`plate_file_jobs`), for the caller to run."""
    out = Path(out)
    mpath = out / "manifest.json"
    manifest = read_manifest(mpath)
    unit = manifest.get("length_unit", "mm")
    f = factor(unit)
    printer = design.printer
    prints = orient_units(out, manifest["units"], printer, f, model, progress, workers=workers)
    if not all(p.orientation.fits for p in prints):
        from brickwork.job.bedfit import grid_suggestion

        raise DesignError("grid", not_fitting_message(prints, printer, grid_suggestion(design, model)))
    placements, method, three_d = pack(prints, printer)
    ids, transforms, jobs = plate_file_jobs(out, PLATES_DIR, prints, placements, unit, f)
    summary = plan_summary(prints, placements, printer, method, three_d, f, PLATES_DIR, ids)
    for e, p, pl in zip(manifest["units"], prints, placements):
        assert e["id"] == p.id
        e["print"] = print_entry(p, pl, transforms[p.id], f, PLATES_DIR, printer.bed)
    manifest["plates"] = summary
    write_manifest(mpath, manifest)
    return summary, jobs
