"""Shared fixtures: built example folders, made once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """built(name) -> output folder of examples/<name>.toml (or the default design for None)."""
    from brickwork.design import load_design
    from brickwork.pipeline import build

    cache = {}

    def get(name, **overrides):
        key = (name, tuple(sorted(overrides.items())))
        if key not in cache:
            path = None if name is None else EXAMPLES / f"{name}.toml"
            design = load_design(path, overrides or None)
            out = tmp_path_factory.mktemp("built") / (name or "default")
            build(design, out, workers=2)
            cache[key] = out
        return cache[key]

    return get
