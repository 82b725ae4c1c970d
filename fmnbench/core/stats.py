"""Verdicts with confidence: paired per-trial differences and seeded bootstrap intervals.

A comparative claim ("A beats B") is judged on the per-trial differences ``d_t`` of A and B
on the same points. The 95 % interval of their mean comes from a percentile bootstrap with a
generator of the root seed (same seed, same interval). The verdict is ``holds`` when the
interval lies above zero in the claimed direction, ``does not hold`` when it lies beyond zero
the other way, and ``tie`` when it contains zero.
"""

from __future__ import annotations

import numpy as np

HOLDS, FAILS, TIE = "holds", "does not hold", "tie"
N_BOOT = 4000
LEVEL = 0.95


def bootstrap_mean_ci(values, rng: np.random.Generator, level: float = LEVEL,
                      n_boot: int = N_BOOT) -> tuple[float, float, float]:
    """``(mean, low, high)``: the mean of ``values`` and its percentile bootstrap interval."""
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    if x.size == 0 or not np.isfinite(x).all():
        raise ValueError("bootstrap needs at least one finite value")
    if x.size == 1:
        return float(x[0]), float(x[0]), float(x[0])
    idx = rng.integers(0, x.size, size=(n_boot, x.size))
    means = x[idx].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return float(x.mean()), float(lo), float(hi)


def paired_verdict(diffs, rng: np.random.Generator, label: str) -> dict:
    """The verdict on "the mean of ``diffs`` is > 0" (``diffs``: claimed-better minus other,
    one per trial) with its interval; ``label`` names the comparison."""
    mean, lo, hi = bootstrap_mean_ci(diffs, rng)
    verdict = HOLDS if lo > 0 else (FAILS if hi < 0 else TIE)
    return {"comparison": label, "mean": mean, "ci95": [lo, hi], "trials": int(np.size(diffs)),
            "verdict": verdict}


def combine(verdicts) -> str:
    """One verdict for a claim made of several comparisons: it holds when every comparison
    holds, fails when any fails, else it is a tie."""
    vs = [v["verdict"] for v in verdicts]
    if vs and all(v == HOLDS for v in vs):
        return HOLDS
    if FAILS in vs:
        return FAILS
    return TIE
