"""``brickwork check OUT``: re-read a written folder and verify every promise it makes.

The check reads only the files (``manifest.json`` and ``units/*.stl``), plus the
nominal cells rebuilt from the design recorded in the manifest. Each STL is
read once; the families of checks then share the loaded meshes:

1. ids       - manifest ids and ``units/*.stl`` files agree;
2. solids    - each file is one closed, manifold, positive solid of the recorded volume;
3. overlaps  - grid neighbours (including diagonals, wrapping on closed walls) do not intersect;
4. tabs      - every tab has the connector tolerance as clearance to its notch (+-3 %);
5. budget    - the volumes add up to the shell minus what was removed;
6. bed       - every unit fits the printer bed in some orientation;
   plates    - every unit on exactly one plate, no overlaps, each 3MF plate (read back with
               lib3mf) naming exactly the manifest's ids of that plate;
   rhino     - model.3dm (read back with rhino3dm): one mesh per id, on its typology's layer,
               user strings as in the manifest (brickwork.verify.files; a file the build did
               not write is "not checked", one it wrote and is missing fails);
7. assembly  - placed in manifest order, each unit slides into place along its
               insertion direction without entering a unit already placed;
8. fit       - the clearance on each side of every tab (brickwork.verify.fit);
9. stability - each unit, when placed, rests on a unit below it or on the ground;
10. surface  - the units' front and back facets against the design surface and its
               offset (a figure; beyond the chord tolerance it is a warning, not a failure).

:func:`write_report` writes the report as ``OUT/check.json`` (sorted keys, no
timings: the same folder gives the same bytes).

All comparisons and figures are in millimetres, whatever ``length_unit`` the
files were written in.
"""

from __future__ import annotations

import json
import os
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from brickwork import lengths
from brickwork.errors import BrickworkError, OutputError
from brickwork.export.manifest import read_manifest
from brickwork.verify.assembly import check_assembly
from brickwork.verify.bed import check_bed_fit, check_plates
from brickwork.verify.budget import check_budget
from brickwork.verify.deviation import check_deviation
from brickwork.verify.fit import check_fit
from brickwork.verify.joints import check_overlaps, check_tab_clearance, grid_pairs, joint_gap_mm
from brickwork.verify.solids import check_solids, float32_step, load_units, signed_volume, to_manifold, units_reach
from brickwork.verify.stability import check_stability

CELL_INSET = 0.01  # fraction of the connector tolerance


@dataclass(frozen=True)
class CheckReport:
    """Result of :func:`run_check`.

    ok : bool
        True when no check failed.
    figures : dict
        JSON-able measurements, one sub-dict per family ("ids", "solids",
        "overlaps", "tabs", "budget", "bed", "assembly") plus "length_unit", "units" and
        "seconds"; each family's dict has its own "ok". Lengths in mm, volumes in mm^3.
    failures : list of str
        One line per failed check, prefixed with its family, naming the unit or joint.
    warnings : list of str
        Findings that do not fail the check (the surface deviation beyond the chord tolerance).
    """

    ok: bool
    figures: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)
    warnings: list = field(default_factory=list)


class NominalCells:
    """Nominal cells rebuilt from the manifest's design, computed once each (mm)."""

    def __init__(self, model, mm_per_unit: float):
        self._model = model
        self._mm_per_unit = mm_per_unit
        self._mesh: dict = {}
        self._manifold: dict = {}
        self.failures: list[str] = []

    def mesh(self, row: int, col: int):
        key = (row, col)
        if key not in self._mesh:
            V, F = self._model.cell_mesh(row, col)
            self._mesh[key] = (np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int64))
        return self._mesh[key]

    def volume(self, row: int, col: int) -> float:
        V, F = self.mesh(row, col)
        return signed_volume(V, F)

    def manifold(self, row: int, col: int, inset: float = 0.0):
        """The cell as a Manifold (mm), moved ``inset`` mm inwards along its vertex normals;
        None (and a failure recorded) when the cell is not a closed solid."""
        from manifold3d import Error

        key = (row, col, inset)
        if key not in self._manifold:
            V, F = self.mesh(row, col)
            if inset:
                V = V - inset * vertex_normals(V, F)
            m = to_manifold(V, F)
            if m.status() != Error.NoError:
                self.failures.append(
                    f"model: nominal cell (row {row}, column {col}) is not a closed solid ({m.status().name})"
                )
                m = None
            self._manifold[key] = m
        return self._manifold[key]

    def bottom_area(self, row: int, col: int) -> float:
        """Area (mm^2) of the cell's bottom face (v = min), where it rests on the row below."""
        from brickwork.unit.block import B_MIN

        V, F, tags = self._model.cell_body(row, col)
        tri = np.asarray(V, dtype=np.float64)[np.asarray(F)[np.asarray(tags) == B_MIN]]
        return float(0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum())

    def frames(self, row: int, col: int, side: str):
        """Joint frames along the interface a tab on ``side`` crosses into cell (row, col)."""
        from brickwork.verify.fit import interface_frames

        if side not in ("right", "top"):
            return None
        return interface_frames(self._model.cell_lattice(row, col), side)


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Angle-weighted unit vertex normals (n, 3) of a closed outward mesh.

    Angle weights make every face meeting at a vertex count by the corner it
    spans, whatever its area or triangulation, so moving the vertices along
    these normals moves every face of a box-like cell inwards (area weights let
    one big face dominate and barely move the small ones).
    """
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
    vn = np.zeros_like(V)
    for k in range(3):
        a = V[F[:, (k + 1) % 3]] - V[F[:, k]]
        b = V[F[:, (k + 2) % 3]] - V[F[:, k]]
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        np.add.at(vn, F[:, k], fn * np.arccos(np.clip(cos, -1.0, 1.0))[:, None])
    length = np.linalg.norm(vn, axis=1)
    length[length == 0] = 1.0
    return vn / length[:, None]


def _manifest_fields(manifest: dict, path: Path):
    """The manifest values the check needs; OutputError naming the missing key."""

    def get(d, *keys):
        cur = d
        for k in keys:
            if not isinstance(cur, dict) or k not in cur:
                raise OutputError(f"{path}: missing {'.'.join(keys)}")
            cur = cur[k]
        return cur

    unit = manifest.get("length_unit", "mm")
    try:
        mm_per_unit = lengths.factor(unit)
    except (KeyError, TypeError) as exc:
        raise OutputError(f"{path}: unknown length_unit {unit!r}") from exc
    grid = get(manifest, "grid")
    rows, columns = int(get(grid, "rows")), int(get(grid, "columns"))
    closed_u = bool(grid.get("closed_u", False))
    tol = float(get(manifest, "design", "connectors", "tolerance"))
    bed = get(manifest, "design", "printer", "bed")
    totals = get(manifest, "totals")
    for k in ("shell_volume", "removed_void", "removed_label", "notch_clearance"):
        get(totals, k)
    for i, u in enumerate(manifest["units"]):
        for k in ("id", "row", "column", "file"):
            if not isinstance(u, dict) or k not in u:
                raise OutputError(f"{path}: units[{i}] has no {k!r}")
    return unit, mm_per_unit, rows, columns, closed_u, tol, bed, totals


def check_ids(out_dir: Path, manifest_units: list[dict]):
    """Manifest ids vs ``units/*.stl`` stems, and each unit's "file" exists."""
    failures: list[str] = []
    ids = [u["id"] for u in manifest_units]
    dup = sorted(i for i, n in Counter(ids).items() if n > 1)
    for d in dup:
        failures.append(f"ids: {d} appears more than once in the manifest")
    stems = {p.stem for p in (out_dir / "units").glob("*.stl")}
    missing = sorted(set(ids) - stems)
    extra = sorted(stems - set(ids))
    for m in missing:
        failures.append(f"ids: {m} is in the manifest but units/{m}.stl is missing")
    for e in extra:
        failures.append(f"ids: units/{e}.stl is not in the manifest")
    for u in manifest_units:
        if not (out_dir / u["file"]).is_file() and u["id"] not in missing:
            failures.append(f"ids: {u['id']}: its file {u['file']} does not exist")
    figures = {"ids_match": not missing and not extra and not dup, "missing": missing,
               "extra": extra, "duplicates": dup}
    return figures, failures


def _rebuild_model(manifest: dict):
    from brickwork import model as model_module

    return model_module.Model.from_manifest(manifest)


def run_check(out_dir, progress: bool = False, workers: int | None = 1) -> CheckReport:
    """Check a written output folder.

    Parameters
    ----------
    out_dir : Path
        The folder ``brickwork build`` wrote (holds ``manifest.json`` and ``units/``).
    progress : bool
        Show tqdm progress bars on stderr.
    workers : int
        Processes for the per-unit and per-joint families (:mod:`brickwork.verify.tasks`);
        the report is the same for any number.

    Raises
    ------
    OutputError
        When the folder or its manifest cannot be read (the CLI exits with 2).

    The calling process is kept on one CPU meanwhile (:func:`brickwork.cpus.single_cpu`):
    the check's workers are forked from it and must not inherit a thread pool.
    """
    from brickwork.cpus import single_cpu

    with single_cpu():
        return _run_check(out_dir, progress, workers)


def _run_check(out_dir, progress: bool, workers: int | None) -> CheckReport:
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise OutputError(f"{out_dir} is not a folder")
    mpath = out_dir / "manifest.json"
    manifest = read_manifest(mpath)
    unit, f, rows, columns, closed_u, tol, bed, totals = _manifest_fields(manifest, mpath)
    munits = manifest["units"]

    failures: list[str] = []
    warnings: list[str] = []
    figures: dict = {"length_unit": unit, "units": len(munits)}
    gap = joint_gap_mm(manifest)
    expected = tol + gap         # tab-to-notch clearance per side
    if gap:
        figures["joint_gap"] = gap

    def add(family, fig, fail):
        figures[family] = {**fig, "ok": not fail}
        failures.extend(fail)

    add("ids", *check_ids(out_dir, munits))

    units = load_units(out_dir, munits, f, progress)
    add("solids", *check_solids(units, f, progress))

    cells_by_rc = {(u.row, u.column): u.id for u in units.values()}
    pairs = grid_pairs(cells_by_rc, rows, columns, closed_u)

    cells = None
    model_error = None
    try:
        cells = NominalCells(_rebuild_model(manifest), f)
    except BrickworkError as exc:
        model_error = f"cannot rebuild the nominal cells from the manifest's design: {exc}"

    receiving_cell = None
    if cells is not None:
        # The receiving cell is inset by 1 % of the tolerance: A and B's cell share a
        # face, and manifold3d may keep a zero-volume sheet of A on a shared face
        # (symbolic perturbation), which would touch B and read as zero clearance.
        # The inset trims only the tab root; the clearance is measured at the tab's
        # sides and tip, which lie away from the cell boundary.
        # ... and by more than the float32 rounding of the files' coordinates
        inset = max(CELL_INSET * tol, 16.0 * float32_step(units_reach(units), f))

        def receiving_cell(row, col):
            return cells.manifold(row, col, inset)

    # --- worker processes (issue 3): the per-unit and per-joint families share out ---
    workers = max(1, int(workers or 1))
    parallel = None
    if workers > 1 and len(units) > 1:
        from brickwork.verify.tasks import run_families

        if cells is not None:
            # the receiving cells the tab check asks for, in its order, made here: the
            # workers inherit them, and a cell that is not a solid is recorded once, in order
            for a in units.values():
                for tab in a.info.get("tabs") or []:
                    b = units.get(tab.get("into")) if isinstance(tab, dict) else None
                    if b is not None and a.manifold is not None and b.manifold is not None:
                        receiving_cell(b.row, b.column)
        parallel = run_families({
            "units": units, "manifest": manifest, "pairs": pairs, "receiving_cell": receiving_cell,
            "frames": cells.frames if cells is not None else None, "expected": expected,
            "bottom_area": cells.bottom_area if cells is not None else None,
            "model": cells._model if cells is not None else None, "mm_per_unit": f,
        }, workers, progress)
    # --- end worker processes ---

    add("overlaps", *(parallel["overlaps"] if parallel else check_overlaps(units, pairs, progress)))
    if model_error is not None:
        failures.append(f"model: {model_error}")

    if cells is not None:
        if parallel:
            add("tabs", *parallel["tabs"])
            add("fit", *parallel["fit"])
        else:
            parts: dict = {}
            fig, fail = check_tab_clearance(units, receiving_cell, expected, progress, parts=parts)
            add("tabs", fig, fail)
            add("fit", *check_fit(units, parts, cells.frames, expected, progress))
    else:
        fig, fail = {"joints_checked": 0, "failing_joints": []}, [f"tabs: not checked ({model_error})"]
        add("tabs", fig, fail)
        add("fit", {"joints_measured": 0, "joints": {}}, [f"fit: not measured ({model_error})"])

    nominal_shell = None
    if cells is not None:
        from tqdm import tqdm

        grid = [(r, c) for r in range(rows) for c in range(columns)]
        nominal_shell = sum(
            cells.volume(r, c)
            for r, c in tqdm(grid, desc="nominal cells", unit="cell", disable=not progress)
        )
    add("budget", *check_budget(units, totals, f, nominal_shell))
    if cells is not None:
        failures += cells.failures

    add("bed", *check_bed_fit(units, bed, progress, mm_per_unit=f))
    add("plates", *check_plates(out_dir, manifest, f, workers))
    from brickwork.verify.files import check_rhino

    add("rhino", *check_rhino(out_dir, manifest))

    add("assembly", *(parallel["assembly"] if parallel else check_assembly(units, manifest, progress)))

    add("stability", *(parallel["stability"] if parallel else
                       check_stability(units, manifest, cells.bottom_area if cells is not None else None,
                                       progress)))

    if cells is not None:
        fig, warn = parallel["surface"] if parallel else check_deviation(units, cells._model, f, progress)
        figures["surface"] = {**fig, "ok": not warn}
        warnings.extend(warn)

    figures["seconds"] = round(time.perf_counter() - t0, 3)
    return CheckReport(ok=not failures, figures=_plain(figures), failures=failures, warnings=warnings)


REPORT_FILE = "check.json"


def report_dict(report: CheckReport) -> dict:
    """The report as written to ``check.json``: ok, figures (without timings), failures, warnings."""
    figures = {k: v for k, v in (report.figures or {}).items() if k != "seconds"}
    return {"ok": bool(report.ok), "figures": figures, "failures": list(report.failures),
            "warnings": list(getattr(report, "warnings", None) or [])}


def report_text(report: CheckReport) -> str:
    """``check.json``'s text: sorted keys, one space indent, a final newline."""
    return json.dumps(_plain(report_dict(report)), indent=1, sort_keys=True, allow_nan=False) + "\n"


def write_report(out_dir, report: CheckReport) -> Path:
    """Write ``OUT/check.json`` atomically (a temporary file renamed into place)."""
    path = Path(out_dir) / REPORT_FILE
    tmp = path.with_name(f".{REPORT_FILE}.{os.getpid()}.tmp")
    try:
        tmp.write_text(report_text(report), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def _plain(obj):
    """Figures as plain JSON types (numpy scalars -> Python, inf/nan -> None)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if np.isfinite(x) else None
    return obj


__all__ = ["CheckReport", "run_check", "check_ids", "NominalCells", "joint_gap_mm", "report_dict",
           "report_text", "write_report", "REPORT_FILE"]
