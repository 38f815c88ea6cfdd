"""Bed fit: every unit fits the printer's build volume, in its recorded print orientation.

A unit whose manifest entry records a plate placement (``"print"``, written by
:mod:`brickwork.job.plates`) is checked there: its mesh moved by the recorded
transform must lie inside the bed. Older manifests without one are checked in
some orientation (the boxes of :func:`box_candidates`). :func:`check_plates`
checks the plates themselves.
"""

from __future__ import annotations

import numpy as np

from brickwork.verify.solids import LoadedUnit


def box_candidates(V: np.ndarray, min_volume_box: bool = True):
    """Extents (3,) of boxes that contain ``V``: axis-aligned, principal axes, trimesh's min-volume box.

    Yielded cheapest first, so a caller can stop at the first that fits. The
    min-volume box needs a solid (qhull fails on flat point sets), so pass
    ``min_volume_box=False`` for meshes that are not valid solids.
    """
    yield np.ptp(V, axis=0)
    centred = V - V.mean(axis=0)
    try:
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
    except np.linalg.LinAlgError:
        axes = None
    if axes is not None:
        yield np.ptp(centred @ axes.T, axis=0)
    if min_volume_box:
        import trimesh

        _, extents = trimesh.bounds.oriented_bounds(V)
        yield np.asarray(extents, dtype=np.float64)


def fit_margin(V: np.ndarray, bed_sorted: np.ndarray, min_volume_box: bool = True) -> tuple[float, np.ndarray]:
    """Smallest margin (bed minus box, sorted dims) of the first candidate box that fits,
    or the best one when none fits; and that box's sorted extents (mm).

    The margin of a fitting unit is therefore a safe lower bound, not the best possible.
    """
    best = -np.inf
    best_ext = None
    for ext in box_candidates(V, min_volume_box):
        ext = np.sort(ext)
        margin = float(np.min(bed_sorted - ext))
        if margin > best:
            best, best_ext = margin, ext
        if best >= 0:
            break
    return best, best_ext


def placed_margin(V_mm: np.ndarray, transform, mm_per_unit: float, bed_mm) -> tuple[float, float]:
    """The unit moved by its recorded 3 x 4 ``transform`` (length unit): (how far (mm) it sticks out
    of the bed, 0 when inside; its margin: the bed minus its box, least over the axes)."""
    T = np.asarray(transform, dtype=np.float64)
    P = V_mm @ T[:, :3].T + T[:, 3] * mm_per_unit
    bed = np.asarray(bed_mm, dtype=np.float64)
    lo, hi = P.min(axis=0), P.max(axis=0)
    out = float(max(0.0, -lo.min(), np.max(hi - bed)))
    return out, float(np.min(bed - (hi - lo)))


def check_bed_fit(units: dict[str, LoadedUnit], bed_mm, progress: bool = False, mm_per_unit: float | None = None):
    """Each unit inside the bed in its recorded orientation (with ``mm_per_unit``), else in some orientation.

    Returns ``(figures, failures)``; figures: units_fitting, units_checked,
    bed (mm), worst_margin_mm (smallest margin over all units; negative = too
    big), worst_margin_unit.
    """
    from tqdm import tqdm

    bed_sorted = np.sort(np.asarray(bed_mm, dtype=np.float64))
    failures: list[str] = []
    fitting = checked = 0
    worst = None
    worst_id = None
    for u in tqdm(units.values(), desc="checking bed fit", unit="unit", disable=not progress):
        if u.V is None or len(u.V) == 0:
            continue
        checked += 1
        placement = (u.info or {}).get("print") if mm_per_unit else None
        if placement and "transform" in placement:
            # rounding of the recorded transform (9 digits) and float32 files: a few nm
            out, margin = placed_margin(u.V, placement["transform"], mm_per_unit, bed_mm)
            if worst is None or margin < worst:
                worst, worst_id = margin, u.id
            if out <= 1e-6 * float(np.max(bed_mm)):
                fitting += 1
            else:
                failures.append(f"bed: {u.id}: in its recorded print orientation (plate {placement.get('plate')}) "
                                f"it sticks out of the bed by {out:.3g} mm")
            continue
        margin, ext = fit_margin(u.V, bed_sorted, min_volume_box=u.manifold is not None)
        if worst is None or margin < worst:
            worst, worst_id = margin, u.id
        if margin >= 0:
            fitting += 1
        else:
            failures.append(
                f"bed: {u.id}: {ext[0]:.2f} x {ext[1]:.2f} x {ext[2]:.2f} mm does not fit the bed "
                f"{bed_sorted[0]:g} x {bed_sorted[1]:g} x {bed_sorted[2]:g} mm in any orientation tried"
            )
    figures = {
        "units_checked": checked,
        "units_fitting": fitting,
        "bed": [float(x) for x in bed_mm],
        "worst_margin_mm": worst,
        "worst_margin_unit": worst_id,
    }
    return figures, failures


def check_plates(out_dir, manifest: dict, mm_per_unit: float, workers: int = 1):
    """Plates: every unit on exactly one plate, no two boxes on a plate closer than the spacing,
    each plate file read back (:func:`brickwork.verify.files.plate_names`: lib3mf when installed)
    holding exactly, in order, the ids the manifest puts on that plate.

    Returns ``(figures, failures)``; a manifest without plates gives ``{"plates": 0}`` and no
    failure, unless the manifest says the build wrote them. Failures name the unit.
    """
    from pathlib import Path

    from brickwork.job.pool import fork_map
    from brickwork.verify.files import READ_ERRORS, plate_names, reader, written

    plates = manifest.get("plates")
    failures: list[str] = []
    if not plates:
        if written(manifest, "plates"):
            return {"plates": 0}, ["plates: the build wrote plates but the manifest records none"]
        return {"plates": 0, "checked": False}, failures
    units = manifest["units"]
    tech = plates.get("technology", "fdm")
    spacing = float(plates.get("spacing", 0.0)) * mm_per_unit
    eps = 1e-6 * max(float(b) for b in plates.get("bed", [1.0])) * mm_per_unit
    axes = 3 if tech == "powder" else 2
    by_plate: dict[int, list] = {}
    for u in units:
        pr = u.get("print")
        if not pr:
            failures.append(f"plates: {u['id']} is on no plate")
            continue
        lo = np.asarray(pr["position"], dtype=np.float64) * mm_per_unit
        by_plate.setdefault(int(pr["plate"]), []).append((u["id"], lo, lo + np.asarray(pr["size"]) * mm_per_unit))
    for k, members in sorted(by_plate.items()):
        lo = np.array([m[1] for m in members])[:, :axes]
        hi = np.array([m[2] for m in members])[:, :axes]
        # pairwise gaps along each axis; two boxes clash when no axis separates them by the spacing
        gap = np.maximum(lo[None, :, :] - hi[:, None, :], lo[:, None, :] - hi[None, :, :]).max(axis=2)
        np.fill_diagonal(gap, np.inf)
        for i, j in zip(*np.nonzero(np.triu(gap < spacing - eps))):
            failures.append(f"plates: {members[i][0]} and {members[j][0]} on plate {k} are "
                            f"{gap[i, j]:.3g} mm apart, less than the spacing {spacing:g} mm")
    how = reader()
    entries = list(plates.get("files", []))

    def read(entry):
        path = Path(out_dir) / entry["file"]
        if not path.is_file():
            return None, f"plates: {entry['file']} is missing (the build wrote it)"
        try:
            return plate_names(path, how), None
        except READ_ERRORS as exc:
            return None, f"plates: cannot read {entry['file']} ({how}): {exc}"

    listed: dict[str, int] = {}
    for entry, (names, error) in zip(entries, fork_map(read, entries, workers, chunks_per_worker=len(entries))):
        if error:
            failures.append(error)
            continue
        file = entry["file"]
        on_plate = [u["id"] for u in units if (u.get("print") or {}).get("plate_file") == file]
        for what, ids in (("its entry in plates.files", list(entry.get("ids", []))),
                          ("the units' print.plate_file", on_plate)):
            if names == ids:
                continue
            failures.append(f"plates: {file} holds {len(names)} objects that are not, in order, the "
                            f"{len(ids)} ids of {what}")
            have, want = set(names), set(ids)
            for i in [i for i in ids if i not in have]:
                failures.append(f"plates: {i} is on {file} by {what} but the file has no object named {i}")
            for n in [n for n in names if n not in want]:
                failures.append(f"plates: {file} holds an object named {n!r} that is not on it by {what}")
        for n in names:
            listed[n] = listed.get(n, 0) + 1
    for u in units:
        if listed.get(u["id"], 0) != 1:
            failures.append(f"plates: {u['id']} is in {listed.get(u['id'], 0)} plate files, not exactly one")
    figures = {"plates": len(by_plate), "lower_bound": plates.get("lower_bound"),
               "units_placed": sum(len(m) for m in by_plate.values()), "checked": True,
               "files_read": len(entries), "reader": how}
    return figures, failures
