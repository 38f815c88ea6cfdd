"""Bed fit: every unit fits the printer's build volume in some orientation."""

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


def check_bed_fit(units: dict[str, LoadedUnit], bed_mm, progress: bool = False):
    """Sorted box extents of each unit must not exceed the sorted bed dimensions.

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
