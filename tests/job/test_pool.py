"""fork_map / fork_start: results in the items' order, the caller free while the workers run."""

from __future__ import annotations

import os

import pytest

from brickwork.job.pool import fork_map, fork_start


def test_fork_start_runs_in_workers_while_the_caller_goes_on():
    parent = os.getpid()
    wait = fork_start(lambda x: (x * x, os.getpid() != parent), range(7), workers=2, chunks_per_worker=7)
    here = sum(range(1000))                       # the caller's own work, meanwhile
    results = wait()
    assert [r for r, _ in results] == [x * x for x in range(7)] and all(w for _, w in results)
    assert here == 499500
    assert fork_map(lambda x: -x, range(5), workers=2) == [0, -1, -2, -3, -4]


def test_fork_start_with_one_worker_runs_in_the_caller_when_waited_for():
    seen = []
    wait = fork_start(seen.append, [1, 2], workers=1)
    assert seen == []
    wait()
    assert seen == [1, 2]


def test_an_error_in_a_worker_is_raised_by_wait():
    def boom(x):
        if x == 3:
            raise ValueError("three")
        return x

    wait = fork_start(boom, range(6), workers=2, chunks_per_worker=6)
    with pytest.raises(ValueError, match="three"):
        wait()
