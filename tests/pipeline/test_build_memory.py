"""What the building process holds while the units come in (issue 5: memory flat in N)."""

from __future__ import annotations

import random
from pathlib import Path

import brickwork.pipeline as pipeline
from brickwork.deliverables import WRITERS
from brickwork.design import load_design
from brickwork.pipeline import build

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
UNITS_ONLY = frozenset(n for n, _ in WRITERS)


def _units_and_manifest(folder: Path):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_units_waiting_for_their_turn_are_written_in_placement_order(tmp_path, monkeypatch):
    """Entries that arrive before their turn wait in a spill file, not in memory: tiles
    handed in in any order (several bands of rows, 4 x 4 tiles) give the same manifest."""
    design = load_design(EXAMPLES / "standard-wall.toml", {"rows": 6, "columns": 9})
    build(design, tmp_path / "a", workers=1, skip=UNITS_ONLY)

    real = pipeline._results

    def shuffled(batches, *args):
        tiles = list(real(batches, *args))
        random.Random(5).shuffle(tiles)
        yield from tiles

    monkeypatch.setattr(pipeline, "_results", shuffled)
    build(design, tmp_path / "b", workers=1, skip=UNITS_ONLY)
    a, b = _units_and_manifest(tmp_path / "a"), _units_and_manifest(tmp_path / "b")
    assert sum(k.startswith("units/") for k in a) == 54 and "manifest.json" in a
    assert a == b          # no spill or line file is left behind either


def test_return_freed_memory_is_harmless():
    pipeline._return_freed_memory()
    pipeline._return_freed_memory()
