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

# the counts of tests/property (property_designs.STATS) are summed over the xdist workers and
# printed by tests/conftest.py, which also enforces the bulk suite's minimum
