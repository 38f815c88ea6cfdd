"""Manifest JSON: deterministic bytes, rounding, and read errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from brickwork.errors import OutputError
from brickwork.export.manifest import read_manifest, round_sig, write_manifest


def _manifest():
    return {
        "units": [{"id": "A1", "volume": 1234.56789012345, "bbox": (np.zeros(3), np.float64(1 / 3))}],
        "length_unit": "mm",
        "totals": {"shell_volume": np.float32(0.1), "units": np.int64(1), "flag": np.bool_(True)},
        "zero": -0.0,
    }


def test_bytes_are_deterministic(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    m = _manifest()
    write_manifest(a, m)
    reordered = dict(reversed(list(m.items())))
    write_manifest(b, reordered)
    assert a.read_bytes() == b.read_bytes()
    text = a.read_text()
    assert text.endswith("}\n") and '\n "length_unit"' in text       # indent=1, sorted keys


def test_rounding_to_nine_significant_digits(tmp_path):
    p = tmp_path / "m.json"
    write_manifest(p, _manifest())
    d = read_manifest(p)
    assert d["units"][0]["volume"] == 1234.56789
    assert d["units"][0]["bbox"] == [[0.0, 0.0, 0.0], 0.333333333]
    assert d["totals"] == {"shell_volume": 0.100000001, "units": 1, "flag": True}
    assert d["zero"] == 0.0 and '"zero": 0.0' in p.read_text()
    assert round_sig(123456789012.0) == 123456789000.0


def test_write_rejects_nan(tmp_path):
    with pytest.raises(ValueError):
        write_manifest(tmp_path / "m.json", {"units": [], "x": float("nan")})


def test_read_errors(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        read_manifest(tmp_path / "manifest.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(OutputError, match="not valid JSON"):
        read_manifest(tmp_path / "bad.json")
    (tmp_path / "nounits.json").write_text(json.dumps({"units": {}}))
    with pytest.raises(OutputError, match="units"):
        read_manifest(tmp_path / "nounits.json")
    (tmp_path / "list.json").write_text("[]")
    with pytest.raises(OutputError):
        read_manifest(tmp_path / "list.json")
