"""Paired bootstrap verdicts: direction, ties, determinism and coverage."""

import numpy as np
import pytest

from fmnbench.core.stats import FAILS, HOLDS, TIE, bootstrap_mean_ci, combine, paired_verdict


def gen(seed=0):
    return np.random.default_rng(seed)


def test_verdict_direction_and_tie():
    x = gen(1).normal(size=40)
    assert paired_verdict(x + 2.0, gen(), "a")["verdict"] == HOLDS
    assert paired_verdict(x - 2.0, gen(), "a")["verdict"] == FAILS
    assert paired_verdict(x - x.mean(), gen(), "a")["verdict"] == TIE


def test_same_seed_same_interval_and_mean_inside():
    x = gen(2).exponential(size=30)
    a, b = bootstrap_mean_ci(x, gen(7)), bootstrap_mean_ci(x, gen(7))
    assert a == b
    assert a[1] <= a[0] <= a[2]


def test_coverage_near_nominal():
    """Against the truth: over many normal samples of size 30 the 95 % interval covers the
    true mean in roughly 95 % of them (percentile bootstrap runs a little narrow)."""
    hits = 0
    g = gen(3)
    for _ in range(300):
        lo, hi = bootstrap_mean_ci(g.normal(1.0, 2.0, size=30), g, n_boot=1000)[1:]
        hits += lo <= 1.0 <= hi
    assert 0.88 <= hits / 300 <= 0.99


def test_combine_and_bad_input():
    h, f, t = ({"verdict": v} for v in (HOLDS, FAILS, TIE))
    assert combine([h, h]) == HOLDS and combine([h, f, t]) == FAILS and combine([h, t]) == TIE
    with pytest.raises(ValueError):
        bootstrap_mean_ci([np.nan, 1.0], gen())
