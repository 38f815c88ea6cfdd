"""Shared fixtures: built example folders, made once per test session."""

from __future__ import annotations

import os
import sys
from collections import Counter
from pathlib import Path

import pytest

import brickwork.cpus  # noqa: E402  (reads the CPUs this process may use before it is pinned)

# Each test process stays on one CPU of its own for the whole session, before anything starts
# a thread pool (manifold3d's TBB, BLAS): the builds and checks under test fork workers, and
# a child forked from a process whose TBB pool has threads hangs in its first parallel
# boolean (brickwork.cpus). The workers those builds fork spread over every CPU again.
brickwork.cpus.pin_worker(int("".join(ch for ch in os.environ.get("PYTEST_XDIST_WORKER", "gw0") if ch.isdigit()) or 0))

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


# --- property design counts (tests/property): summed over pytest-xdist workers ----------------
_MERGED: Counter = Counter()


def _local_stats() -> Counter:
    mod = sys.modules.get("property_designs")
    return Counter(getattr(mod, "STATS", {}) or {})


def _bulk_limits(stats):
    mod = sys.modules.get("test_property_build")
    if mod is not None:
        return mod.BULK_SHARDS, mod.BULK_MIN_OK
    return stats.get("bulk tests: shards"), stats.get("bulk tests: min ok")


def pytest_sessionfinish(session, exitstatus):
    workeroutput = getattr(session.config, "workeroutput", None)
    stats = _local_stats()
    mod = sys.modules.get("test_property_build")
    if workeroutput is not None:                   # an xdist worker: hand the counts over
        out = dict(stats)
        if mod is not None:
            out["bulk tests: shards"], out["bulk tests: min ok"] = mod.BULK_SHARDS, mod.BULK_MIN_OK
        workeroutput["brickwork_stats"] = out
        return
    total = _MERGED + stats
    shards, min_ok = _bulk_limits(total)
    for k in ("bulk tests: shards", "bulk tests: min ok"):
        total.pop(k, None)
    session.config._brickwork_stats = total
    ok = total["bulk: built and checked"]
    # the whole bulk suite ran in the CI profile: it must have built and checked min_ok designs
    if (shards and os.environ.get("HYPOTHESIS_PROFILE", "ci") == "ci" and total["bulk tests: run"] == shards
            and ok < min_ok):
        session.config._brickwork_short = f"bulk property suite: {ok} designs built and checked, fewer than {min_ok}"
        session.exitstatus = 1


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    out = dict(getattr(node, "workeroutput", {}).get("brickwork_stats", {}))
    for k in ("bulk tests: shards", "bulk tests: min ok"):     # the same on every worker: keep one
        if k in out:
            _MERGED[k] = out.pop(k)
    _MERGED.update(out)


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    stats = getattr(config, "_brickwork_stats", None)
    if not stats:
        return
    tr = terminalreporter
    tr.section("brickwork property designs")
    for key in sorted(stats):
        tr.write_line(f"{key}: {stats[key]}")
    short = getattr(config, "_brickwork_short", None)
    if short:
        tr.write_line(f"FAILED: {short}", red=True)
