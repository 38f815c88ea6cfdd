"""The manifest (OUT/manifest.json): deterministic JSON.

Floats are rounded to 9 significant digits and keys sorted, so the same build
writes the same bytes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from brickwork.errors import OutputError

SIGNIFICANT_DIGITS = 9


def round_sig(x: float, digits: int = SIGNIFICANT_DIGITS) -> float:
    """``x`` rounded to ``digits`` significant digits (-0.0 becomes 0.0)."""
    if not math.isfinite(x):
        raise ValueError(f"non-finite number {x!r} cannot go into the manifest")
    return float(f"{x:.{digits}g}") + 0.0


def to_jsonable(obj: Any) -> Any:
    """A copy of ``obj`` with floats rounded and numpy/tuple/Path values made plain JSON."""
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return round_sig(float(obj))
    if isinstance(obj, str) or obj is None:
        return obj
    if isinstance(obj, Path):
        return obj.as_posix()
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    raise TypeError(f"cannot write {type(obj).__name__} into the manifest")


def dumps_manifest(manifest: dict) -> str:
    """The exact text :func:`write_manifest` writes."""
    return json.dumps(to_jsonable(manifest), sort_keys=True, indent=1, allow_nan=False) + "\n"


def write_manifest_streamed(path, header: dict, unit_lines) -> None:
    """Write the manifest ``{**header, "units": [...]}`` with the units streamed.

    ``unit_lines`` yields each unit already encoded by :func:`dumps_unit`, in
    order; nothing but one unit is held in memory. The text is byte-identical
    to ``write_manifest(path, {**header, "units": units})`` ("units" sorts after
    every header key).
    """
    path = Path(path)
    if any(k >= "units" for k in header):
        raise ValueError("header keys must sort before 'units'")
    head = json.dumps(to_jsonable({**header, "units": []}), sort_keys=True, indent=1, allow_nan=False)
    assert head.endswith(' "units": []\n}')
    try:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(head[: -len("[]\n}")] + "[")
            first = True
            for text in unit_lines:
                fh.write(("\n" if first else ",\n") + text)
                first = False
            fh.write("\n ]\n}\n" if not first else "]\n}\n")
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc


def dumps_unit(unit: dict) -> str:
    """One unit as it stands inside the manifest's "units" list (indented two levels)."""
    text = json.dumps(to_jsonable(unit), sort_keys=True, indent=1, allow_nan=False)
    return "\n".join("  " + line for line in text.splitlines())


def write_manifest(path, manifest: dict) -> None:
    """Write ``manifest`` as deterministic JSON (sorted keys, indent 1, 9 significant digits).

    Raises OutputError when the file cannot be written; ValueError/TypeError on
    values JSON cannot hold (NaN, infinity, unknown types).
    """
    path = Path(path)
    text = dumps_manifest(manifest)
    try:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc


def read_manifest(path) -> dict:
    """Read a manifest; OutputError if missing, unreadable, not JSON or without a "units" list."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise OutputError(f"{path} does not exist (not a brickwork output folder?)") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise OutputError(f"cannot read {path}: {exc}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise OutputError(f"{path} is not valid JSON: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("units"), list):
        raise OutputError(f"{path} is not a brickwork manifest (no \"units\" list)")
    return data


__all__ = ["write_manifest", "read_manifest", "dumps_manifest", "to_jsonable", "round_sig"]
