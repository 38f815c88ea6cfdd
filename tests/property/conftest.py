"""Hypothesis profiles for the property tests.

HYPOTHESIS_PROFILE=ci (default): deterministic (derandomize, no example database), sized so
that the whole tests/property folder runs in about 60-90 s on one core; no shrinking, so a
failure is reported quickly (the message carries the full design TOML).
HYPOTHESIS_PROFILE=nightly: 500 examples per test, random, with shrinking and the database.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, Phase, settings

_SLOW = [HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large]

settings.register_profile(
    "ci",
    max_examples=22,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=_SLOW,
    phases=(Phase.explicit, Phase.reuse, Phase.generate, Phase.target),
    print_blob=False,
)
settings.register_profile(
    "nightly",
    max_examples=500,
    deadline=None,
    suppress_health_check=_SLOW,
    print_blob=True,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    try:
        from property_designs import STATS
    except ImportError:
        return
    if not STATS:
        return
    tr = terminalreporter
    tr.section("brickwork property designs")
    for key in sorted(STATS):
        tr.write_line(f"{key}: {STATS[key]}")
