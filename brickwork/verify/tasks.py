"""The check's per-unit and per-joint work in worker processes, joined to the serial result.

:func:`brickwork.verify.check.run_check` with ``workers > 1`` loads the units and
checks the solids in its own process, then forks ``workers`` processes that
inherit the loaded meshes and Manifolds (nothing is pickled but the figures
coming back) and share out:

* ``overlaps``  - contiguous runs of the neighbour pairs;
* ``tabs`` and ``fit`` - contiguous runs of the units (in manifest order) whose tabs
  are checked; the fit of each tab found is measured in the same process, from the
  same tab part;
* ``assembly``  - contiguous runs of the placement sequence
  (:func:`brickwork.verify.assembly.placement_sequence`);
* ``stability`` and ``surface`` (deviation) - each a single task as a whole.

Every task calls the family's own function (on a part of the work), and the
``merge_*`` functions join the parts exactly as the serial loop accumulates them
(counts summed, least and greatest values taken, the first worst kept on ties,
failures in the serial order), so ``check.json`` is byte for byte the one a
1-worker check writes; ``tests/verify/test_check_files.py`` compares them, on
good and on broken folders.
"""

from __future__ import annotations

import multiprocessing as mp

_STATE: dict | None = None   # the running check's loaded units etc., inherited by forked workers


class _Shown(dict):
    """Units to iterate over (``values()``/``items()``) while every unit can be looked up."""

    def __init__(self, shown: dict, everything: dict):
        super().__init__(shown)
        self._all = everything

    def get(self, key, default=None):
        return self._all.get(key, default)

    def __getitem__(self, key):
        return self._all[key]


def _runs(items: list, parts: int) -> list[list]:
    """``items`` cut into at most ``parts`` contiguous runs of nearly equal length."""
    parts = max(1, min(parts, len(items)))
    size, extra = divmod(len(items), parts)
    out, start = [], 0
    for k in range(parts):
        end = start + size + (1 if k < extra else 0)
        if end > start:
            out.append(items[start:end])
        start = end
    return out


# --- tasks (run in the workers; read _STATE) ---------------------------------------------
def _task(job):
    kind, arg = job
    s = _STATE
    if kind == "overlaps":
        from brickwork.verify.joints import check_overlaps

        return check_overlaps(s["units"], arg)
    if kind == "tabfit":
        return _tabfit(arg)
    if kind == "assembly":
        from brickwork.verify.assembly import check_assembly

        return check_assembly(s["units"], s["manifest"], only=frozenset(arg))
    if kind == "stability":
        from brickwork.verify.stability import check_stability

        return check_stability(s["units"], s["manifest"], s["bottom_area"])
    if kind == "deviation":
        from brickwork.verify.deviation import check_deviation

        return check_deviation(s["units"], s["model"], s["mm_per_unit"])
    raise ValueError(kind)


def _tabfit(ids):
    """Per unit of ``ids``: its tabs' (figures, failures); per tab found: (name, fit figures, failures),
    the fit of all the run's tabs measured at once."""
    from brickwork.verify.fit import check_fit_each
    from brickwork.verify.joints import check_tab_clearance

    s = _STATE
    units = s["units"]
    tabs, parts = [], {}
    for uid in ids:
        tabs.append(check_tab_clearance(_Shown({uid: units[uid]}, units), s["receiving_cell"], s["expected"],
                                        parts=parts))
    return tabs, check_fit_each(units, parts, s["frames"], s["expected"])


# --- merges (the serial loops' accumulation, over parts in order) --------------------------
def _least(values):
    values = [v for v in values if v is not None]
    return min(values) if values else None


def _most(values):
    values = [v for v in values if v is not None]
    return max(values) if values else None


def _first_worst(parts, ratio_key: str, other_keys: tuple, start: float = 0.0):
    """The serial ``if ratio > worst`` over parts in order: (worst ratio, the other keys of that part)."""
    worst, others = start, None
    for fig in parts:
        if fig[ratio_key] > worst:
            worst, others = fig[ratio_key], {k: fig[k] for k in other_keys}
    return worst, others


def merge_overlaps(results):
    figs = [f for f, _ in results]
    worst, other = _first_worst(figs, "worst_overlap_ratio", ("worst_overlap_pair",))
    return ({"pairs_checked": sum(f["pairs_checked"] for f in figs),
             "pairs_skipped": sum(f["pairs_skipped"] for f in figs),
             "worst_overlap_ratio": worst,
             "worst_overlap_pair": other["worst_overlap_pair"] if other else None},
            [x for _, fail in results for x in fail])


def merge_tabs(results, tolerance_mm: float):
    figs = [f for f, _ in results]
    lo = _least(f["min_clearance"] for f in figs)
    hi = _most(f["max_clearance"] for f in figs)
    return ({"joints_checked": sum(f["joints_checked"] for f in figs),
             "joints_skipped": sum(f["joints_skipped"] for f in figs),
             "tolerance": tolerance_mm,
             "min_clearance": lo,
             "max_clearance": hi,
             "min_clearance_ratio": None if lo is None else lo / tolerance_mm,
             "max_clearance_ratio": None if hi is None else hi / tolerance_mm,
             "failing_joints": [j for f in figs for j in f["failing_joints"]]},
            [x for _, fail in results for x in fail])


def merge_fit(results, empty):
    """``results``: (joint name, figures, failures) of single-joint check_fit calls; ``empty``: the
    figures of check_fit on no joint (method and expected clearance)."""
    results = sorted(results, key=lambda r: r[0])
    figs = [f for _, f, _ in results]
    lo = _least(f["min_side_clearance"] for f in figs)
    hi = _most(f["max_side_clearance"] for f in figs)
    expected = empty["expected_clearance"]
    table = {}
    for f in figs:
        table.update(f["joints"])
    out = dict(empty)
    out.update({"joints_measured": sum(f["joints_measured"] for f in figs),
                "sides_measured": sum(f["sides_measured"] for f in figs),
                "entry_sides": sum(f["entry_sides"] for f in figs),
                "min_side_clearance": lo,
                "max_side_clearance": hi,
                "min_side_ratio": None if lo is None else lo / expected,
                "max_side_ratio": None if hi is None else hi / expected,
                "failing_joints": [j for f in figs for j in f["failing_joints"]],
                "joints": table})
    return out, [x for _, _, fail in results for x in fail]


def merge_assembly(results):
    figs = [f for f, _ in results]
    worst, other = _first_worst(figs, "worst_intersection_ratio",
                                ("worst_intersection_depth", "worst_intersection"))
    samples = [f["samples_per_unit"] for f in figs if f["samples_per_unit"]]
    return ({"units_checked": sum(f["units_checked"] for f in figs),
             "units_insertable": sum(f["units_insertable"] for f in figs),
             "pairs_checked": sum(f["pairs_checked"] for f in figs),
             "samples_per_unit": [min(s[0] for s in samples), max(s[1] for s in samples)] if samples else None,
             "worst_intersection_ratio": worst,
             "worst_intersection_depth": other["worst_intersection_depth"] if other else 0.0,
             "worst_intersection": other["worst_intersection"] if other else None,
             "swept_pairs": sum(f.get("swept_pairs", 0) for f in figs),
             "worst_swept_ratio": max((f.get("worst_swept_ratio", 0.0) for f in figs), default=0.0),
             "failing": [x for f in figs for x in f["failing"]]},
            [x for _, fail in results for x in fail])


# --- running -----------------------------------------------------------------------------
def run_families(state: dict, workers: int, progress: bool = False) -> dict:
    """Overlaps, tabs, fit, assembly, stability and surface of ``state`` on ``workers`` forked
    processes; returns ``{family: (figures, failures)}`` ("surface": (figures, warnings)).

    ``state``: units (loaded, solids checked), manifest, pairs, receiving_cell, frames,
    expected (mm), bottom_area, model, mm_per_unit; cells must be computed already where a
    failure would be recorded (see run_check).
    """
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool

    from brickwork.errors import GeometryError
    from brickwork.verify.assembly import placement_sequence
    from brickwork.verify.fit import check_fit

    global _STATE
    units = state["units"]
    n = 4 * workers
    jobs = [("stability", None), ("deviation", None)]
    assembly = _runs([u.id for u in placement_sequence(units)], n)
    tabfit = _runs(list(units), n)
    overlaps = _runs(list(state["pairs"]), n)
    with_cells = state.get("receiving_cell") is not None
    jobs += [("assembly", r) for r in assembly] + ([("tabfit", r) for r in tabfit] if with_cells else [])
    jobs += [("overlaps", r) for r in overlaps]
    if state.get("model") is None:
        jobs.remove(("deviation", None))
    _STATE = state
    results = [None] * len(jobs)
    try:
        from brickwork.cpus import pin_worker

        # forked from a process kept on one CPU (brickwork.cpus.single_cpu), each on a CPU of its own
        ex = cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("fork"), initializer=pin_worker)
        try:
            futures = {ex.submit(_task, job): k for k, job in enumerate(jobs)}
            bar = None
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=len(jobs), desc="checking", unit="task", leave=False)
            for fut in cf.as_completed(futures):
                results[futures[fut]] = fut.result()
                if bar is not None:
                    bar.update(1)
            if bar is not None:
                bar.close()
        except BrokenProcessPool:
            raise GeometryError(None, "a check worker process died (killed, or out of memory)") from None
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
    finally:
        _STATE = None

    def of(kind):
        return [res for (k, _), res in zip(jobs, results) if k == kind]

    out = {"stability": of("stability")[0]}
    if state.get("model") is not None:
        out["surface"] = of("deviation")[0]
    out["overlaps"] = merge_overlaps(of("overlaps")) if overlaps else _serial_overlaps(units)
    if with_cells:
        tab_parts = [t for tabs, _ in of("tabfit") for t in tabs]
        fit_parts = [f for _, fits in of("tabfit") for f in fits]
        out["tabs"] = merge_tabs(tab_parts, state["expected"])
        out["fit"] = merge_fit(fit_parts, check_fit(units, {}, state["frames"], state["expected"])[0])
    out["assembly"] = merge_assembly(of("assembly"))
    return out


def _serial_overlaps(units):
    from brickwork.verify.joints import check_overlaps

    return check_overlaps(units, [])


def default_workers() -> int:
    """One worker per CPU brickwork may use (read before it keeps itself on one)."""
    from brickwork.cpus import count

    return count()


__all__ = ["run_families", "merge_overlaps", "merge_tabs", "merge_fit", "merge_assembly", "default_workers"]
