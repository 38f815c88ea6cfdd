"""Manifest JSON: deterministic bytes, rounding, and read errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from brickwork.errors import OutputError
from pathlib import Path

from brickwork.export.manifest import dumps_unit, read_manifest, round_sig, to_jsonable, write_manifest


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


def _json_unit(unit):
    """dumps_unit's definition: json.dumps(indent=1), every line indented two more spaces."""
    text = json.dumps(to_jsonable(unit), sort_keys=True, indent=1, allow_nan=False)
    return "\n".join("  " + line for line in text.splitlines())


class _Dict(dict):
    pass


@pytest.mark.parametrize("unit", [
    {},
    {"a": [], "b": {}, "c": [[], {}, [[]], [{}]], "d": (1, (2, 3)), "e": np.zeros((0, 3))},
    {"b": 1e-7, "a": 1e300, "c": -0.0, "d": 5e-324, "e": 123456789012.0, "f": 2 / 3, "g": np.float32(1.1)},
    {"i": np.int64(-3), "j": 10**30, "t": True, "f": np.bool_(False), "n": None, "arr": np.arange(6.0).reshape(2, 3)},
    {"id": "é\u2028\x85\x0b\"\\/\n\t", "ü": "日本", 1: "an int key", None: "a None key", "p": Path("units/a b.stl")},
    _Dict(z={"y": {"x": [1, [2, [3, {"k": "v"}]]]}}, a=_Dict()),
], ids=["empty", "containers", "floats", "scalars", "strings", "nested"])
def test_dumps_unit_is_json_dumps_indented(unit):
    """dumps_unit writes the text json.dumps(to_jsonable(unit), sort_keys=True, indent=1) writes."""
    assert dumps_unit(unit) == _json_unit(unit)


@pytest.mark.parametrize("unit", [{"a": float("nan")}, {"b": [1.0, np.inf]}, {"z": np.float64("nan"), "a": -np.inf},
                                  {"s": {1, 2}}, {"a": np.array(1.0)}])
def test_dumps_unit_raises_as_json_dumps(unit):
    with pytest.raises((ValueError, TypeError)) as expected:
        _json_unit(unit)
    with pytest.raises(expected.type, match=re.escape(str(expected.value))):
        dumps_unit(unit)
