"""Joint checks: neighbours must not overlap, and every tab must sit in its notch
with the design clearance (the connector tolerance) all round."""

from __future__ import annotations

from typing import Callable

import numpy as np

from brickwork.verify.solids import LoadedUnit


def joint_gap_mm(manifest: dict) -> float:
    """The design's gap between units at their joints (mm), 0 when the design has none."""
    design = manifest.get("design") or {}
    for section in ("printer", "connectors"):
        value = (design.get(section) or {}).get("joint_gap")
        if isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value):
            return max(float(value), 0.0)
    return 0.0


OVERLAP_REL_TOL = 1e-9
CLEARANCE_LOW = 0.97
CLEARANCE_HIGH = 1.03
SEARCH_FACTOR = 3.0
# Pieces of a tab part smaller than this fraction of its largest piece are
# float32 slivers along the shared face, not tabs.
SLIVER_FRACTION = 1e-3


AROUND = tuple((dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc)


def cells_around(cells: dict, row: int, col: int, rows: int, columns: int, closed_u: bool,
                 offsets=AROUND) -> list:
    """Ids of the cells at ``offsets`` from (row, col) that exist (columns wrap when closed_u),
    each once and never the cell itself."""
    me = cells.get((row, col))
    out = []
    for dr, dc in offsets:
        rr, cc = row + dr, col + dc
        if closed_u and columns > 0:
            cc %= columns
        if not (0 <= rr < rows and 0 <= cc < columns):
            continue
        b = cells.get((rr, cc))
        if b is not None and b != me and b not in out:
            out.append(b)
    return out


def grid_pairs(cells: dict[tuple[int, int], str], rows: int, columns: int, closed_u: bool):
    """Unordered pairs of ids of grid neighbours, each pair once, in a stable order.

    Neighbours are left/right, below/above and the four diagonals (row +-1,
    column +-1); with ``closed_u`` columns wrap around. ``cells`` maps
    (row, column) to unit id; cells missing from it are skipped.
    """
    seen: set[frozenset] = set()
    pairs: list[tuple[str, str]] = []
    for (r, c), a in sorted(cells.items()):
        for b in cells_around(cells, r, c, rows, columns, closed_u, ((0, 1), (1, 0), (1, 1), (1, -1))):
            key = frozenset((a, b))
            if key not in seen:
                seen.add(key)
                pairs.append((a, b))
    return pairs


def check_overlaps(units: dict[str, LoadedUnit], pairs, progress: bool = False):
    """Intersection volume of each neighbour pair must be <= 1e-9 x the smaller volume.

    Returns ``(figures, failures)``; figures: pairs_checked, pairs_skipped
    (a unit was not a valid solid), worst_overlap_ratio, worst_overlap_pair.
    """
    from manifold3d import Error
    from tqdm import tqdm

    failures: list[str] = []
    checked = skipped = 0
    worst = 0.0
    worst_pair = None
    for a_id, b_id in tqdm(pairs, desc="checking overlaps", unit="pair", disable=not progress):
        a, b = units.get(a_id), units.get(b_id)
        if a is None or b is None or a.manifold is None or b.manifold is None:
            skipped += 1
            continue
        checked += 1
        inter = a.manifold ^ b.manifold
        if inter.status() != Error.NoError:
            failures.append(f"overlap: {a_id}/{b_id}: intersection failed ({inter.status().name})")
            continue
        ratio = max(inter.volume(), 0.0) / max(min(a.volume, b.volume), 1e-300)
        if ratio > worst:
            worst, worst_pair = ratio, f"{a_id}/{b_id}"
        if ratio > OVERLAP_REL_TOL:
            failures.append(
                f"overlap: {a_id}/{b_id} overlap by {inter.volume():.3g} mm^3 "
                f"({ratio:.2e} of the smaller unit, limit {OVERLAP_REL_TOL:g})"
            )
    figures = {
        "pairs_checked": checked,
        "pairs_skipped": skipped,
        "worst_overlap_ratio": worst,
        "worst_overlap_pair": worst_pair,
    }
    return figures, failures


def _tab_part(a_manifold, cell_manifold):
    """The part of unit A inside B's nominal cell, float32 slivers dropped.

    Returns ``(manifold or None, volume mm^3)``.
    """
    from manifold3d import Error, Manifold

    part = a_manifold ^ cell_manifold
    if part.status() != Error.NoError or part.is_empty():
        return None, 0.0
    pieces = part.decompose()
    if len(pieces) > 1:
        vols = [p.volume() for p in pieces]
        keep = [p for p, v in zip(pieces, vols) if v >= SLIVER_FRACTION * max(vols)]
        part = Manifold.compose(keep) if len(keep) > 1 else keep[0]
    return part, part.volume()


def check_tab_clearance(
    units: dict[str, LoadedUnit],
    cell_manifold: Callable[[int, int], object],
    tolerance_mm: float,
    progress: bool = False,
    parts: dict | None = None,
):
    """Each tab's gap to the notch walls of the unit it enters must be the tolerance (+-3%).

    For unit A and each ``{"side", "into": B}`` in its manifest ``tabs``: the
    tab part is A intersected with B's nominal cell (``cell_manifold(row, col)``,
    a Manifold in mm, or None when the cell is unavailable); its clearance is
    ``tab.min_gap(B, 3 x tolerance)``. Passes when the tab part has positive
    volume and ``0.97 tol <= clearance <= 1.03 tol``.

    ``parts``, when given, receives ``{"A->B": (A id, B id, tab side, tab part)}`` for every
    tab found, so that :func:`brickwork.verify.fit.check_fit` measures the same parts.

    Returns ``(figures, failures)``; figures: joints_checked, joints_skipped,
    min_clearance / max_clearance (mm), min_clearance_ratio /
    max_clearance_ratio (of the tolerance), failing_joints ["A1->A2", ...].
    """
    from tqdm import tqdm

    failures: list[str] = []
    failing: list[str] = []
    checked = skipped = 0
    lo = hi = None
    search = SEARCH_FACTOR * tolerance_mm
    joints = [(a, tab) for a in units.values() for tab in (a.info.get("tabs") or [])]
    for a, tab in tqdm(joints, desc="checking tabs", unit="joint", disable=not progress):
        b_id = tab.get("into") if isinstance(tab, dict) else None
        name = f"{a.id}->{b_id}"
        b = units.get(b_id)
        if b is None:
            failures.append(f"tabs: {name}: tab enters unknown unit {b_id!r}")
            failing.append(name)
            continue
        if a.manifold is None or b.manifold is None:
            bad = a.id if a.manifold is None else b.id
            failures.append(f"tabs: {name}: not checked, unit {bad} is not a valid solid")
            failing.append(name)
            skipped += 1
            continue
        cell = cell_manifold(b.row, b.column)
        if cell is None:
            failures.append(f"tabs: {name}: not checked, no nominal cell for {b.id}")
            failing.append(name)
            skipped += 1
            continue
        checked += 1
        part, vol = _tab_part(a.manifold, cell)
        if part is None or not vol > 0:
            failures.append(f"tabs: {name}: no tab found ({a.id} does not reach into {b.id}'s cell)")
            failing.append(name)
            continue
        if parts is not None:
            parts[name] = (a.id, b.id, tab.get("side"), part)
        gap = part.min_gap(b.manifold, search)
        lo = gap if lo is None else min(lo, gap)
        hi = gap if hi is None else max(hi, gap)
        if not (CLEARANCE_LOW * tolerance_mm <= gap <= CLEARANCE_HIGH * tolerance_mm):
            what = "too tight" if gap < tolerance_mm else "too loose"
            shown = f">= {gap:.4g}" if gap >= search else f"{gap:.4g}"
            failures.append(
                f"tabs: {name}: clearance {shown} mm is {what} "
                f"(tolerance {tolerance_mm:g} mm, accepted {CLEARANCE_LOW * tolerance_mm:.4g}"
                f"..{CLEARANCE_HIGH * tolerance_mm:.4g} mm)"
            )
            failing.append(name)
    figures = {
        "joints_checked": checked,
        "joints_skipped": skipped,
        "tolerance": tolerance_mm,
        "min_clearance": lo,
        "max_clearance": hi,
        "min_clearance_ratio": None if lo is None else lo / tolerance_mm,
        "max_clearance_ratio": None if hi is None else hi / tolerance_mm,
        "failing_joints": failing,
    }
    return figures, failures
