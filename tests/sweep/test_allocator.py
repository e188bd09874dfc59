"""The allocator's thresholds are raised once per process, only when glibc's trim
threshold is pinned in the environment (as a Dask nanny does for its workers)."""

from __future__ import annotations

import os
import subprocess
import sys

from symdesign.sweep.allocator import tune_allocator

PROBE = ("from symdesign.sweep.allocator import tune_allocator\n"
         "print(tune_allocator(), tune_allocator())\n")


def _run(env_extra: dict[str, str]) -> str:
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    env.update(env_extra)
    return subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                          text=True, check=True).stdout.split()


def test_set_once_when_the_trim_threshold_is_pinned():
    assert _run({"MALLOC_TRIM_THRESHOLD_": "65536"}) == ["True", "False"]


def test_untouched_without_the_variable():
    assert _run({}) == ["False", "False"]
    assert tune_allocator({}) is False
