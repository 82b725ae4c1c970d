"""How links live in a network that changes every step: survival, lifetimes, predictability.

Edges are int64 keys ``i * n + j`` of canonical edges (:func:`edge_keys`). A
:class:`LinkTracker` is fed one key set per step; an edge's *lifetime* is the number of
consecutive steps it is present. Lifetimes still running when the run ends are *censored*
(only known to be at least that long), so the survival curve is the Kaplan-Meier estimate
``S(t) = prod_{t_i <= t} (1 - d_i / n_i)`` over the distinct observed lifetimes t_i, with d_i
the links that ended after exactly t_i steps and n_i those observed at least t_i steps.
"""

from __future__ import annotations

import numpy as np


def edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Sorted unique int64 keys ``i * n + j`` of canonical (i < j, sorted) edges."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if e.size == 0:
        return np.zeros(0, np.int64)
    return e[:, 0] * np.int64(n) + e[:, 1]


#: Key sets at least this long are intersected by the parallel kernel
#: (:func:`fmnbench.metrics.step_sampling.shared_edge_count`), shorter ones by numpy.
_KERNEL_MIN_KEYS = 50_000


def _overlap(a: np.ndarray, b: np.ndarray) -> tuple[int, int]:
    """(|a ∩ b|, |a ∪ b|) of two sorted unique key arrays."""
    if min(len(a), len(b)) >= _KERNEL_MIN_KEYS:
        from ..metrics.step_sampling import shared_edge_count

        kept = shared_edge_count(a, b)
    else:
        kept = int(np.intersect1d(a, b, assume_unique=True).size)
    return kept, len(a) + len(b) - kept


def jaccard(a: np.ndarray, b: np.ndarray) -> float:
    """|a ∩ b| / |a ∪ b| of two sorted unique key arrays (1 for two empty sets)."""
    kept, union = _overlap(a, b)
    return kept / union if union else 1.0


def churn(prev_keys, keys) -> dict:
    """Edge churn between two edge-key sets: kept, added, removed, Jaccard, survival
    (kept / previous). NaN-filled when there is no previous set."""
    if prev_keys is None:
        return churn_counts(None, len(keys), None)
    kept, _ = _overlap(prev_keys, keys)
    return churn_counts(len(prev_keys), len(keys), kept)


def churn_counts(n_prev: int | None, n_now: int, kept: int | None) -> dict:
    """:func:`churn` from the sizes of the two edge sets and how many edges they share
    (``n_prev`` None: no previous set, NaN-filled)."""
    if n_prev is None:
        nan = float("nan")
        return dict(kept=nan, added=nan, removed=nan, jaccard=nan, survival=nan)
    union = n_prev + n_now - kept
    return dict(kept=kept, added=n_now - kept, removed=n_prev - kept,
                jaccard=kept / union if union else 1.0,
                survival=kept / n_prev if n_prev else 1.0)


class LinkTracker:
    """Birth step of every present link; the lifetimes of the links that ended."""

    def __init__(self):
        self.keys = np.zeros(0, np.int64)  # present links, sorted
        self.born = np.zeros(0, np.int64)  # their first step
        self.ended: list[np.ndarray] = []  # lifetimes of links that disappeared
        self.cut: list[np.ndarray] = []  # lifetimes of links censored before the end
        self.step = -1

    def update(self, keys: np.ndarray, censored=None) -> int:
        """The links present at the next step (sorted unique keys). Present links missing now
        whose keys are in ``censored`` (e.g. an endpoint left the data) are censored: only
        known to have lived at least this long. Returns how many of ``keys`` were present
        at the step before (the links kept)."""
        self.step += 1
        keys = np.asarray(keys, dtype=np.int64)
        old = self.keys
        # one binary search of the new keys in the old ones gives both directions: the old
        # keys found are exactly those at the found positions (both arrays sorted, unique)
        if len(old):
            pos = np.minimum(np.searchsorted(old, keys), len(old) - 1)
            found = old[pos] == keys
            missing = np.ones(len(old), bool)
            missing[pos[found]] = False
            born = np.where(found, self.born[pos], self.step)
        else:
            found = np.zeros(len(keys), bool)
            missing = np.zeros(0, bool)
            born = np.full(len(keys), self.step, np.int64)
        cut = np.zeros(len(old), bool)
        if censored is not None and len(censored):
            cut = missing & np.isin(old, censored)
            self.cut.append(self.step - self.born[cut])
        self.ended.append(self.step - self.born[missing & ~cut])
        # a present link keeps its birth step; a new one is born now
        self.keys, self.born = keys, born.astype(np.int64)
        return int(np.count_nonzero(found))

    def lifetimes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(durations, observed)``: every link's lifetime in steps and whether it ended
        (False: still present at the last step, censored)."""
        ended = np.concatenate(self.ended) if self.ended else np.zeros(0, np.int64)
        cut = np.concatenate(self.cut) if self.cut else np.zeros(0, np.int64)
        running = self.step + 1 - self.born
        return (np.concatenate([ended, cut, running]).astype(np.int64),
                np.concatenate([np.ones(len(ended), bool), np.zeros(len(cut) + len(running),
                                                                    bool)]))


def kaplan_meier(durations, observed) -> tuple[np.ndarray, np.ndarray]:
    """``(t, S(t))`` at the distinct ended lifetimes (module docstring); S starts at 1.

    The counts come from one sort (those at risk at t: the lifetimes >= t) and the product
    from ``np.cumprod``, which multiplies in order: the same numbers as the product taken
    factor by factor, in one pass instead of a pass over every lifetime per distinct t."""
    d = np.asarray(durations, dtype=np.int64)
    obs = np.asarray(observed, dtype=bool)
    times, deaths = np.unique(d[obs], return_counts=True)
    at_risk = len(d) - np.searchsorted(np.sort(d), times, side="left")
    return times, np.cumprod(1.0 - deaths / at_risk)


def median_of_curve(t: np.ndarray, s: np.ndarray) -> float:
    """The smallest t with S(t) <= 1/2 of a :func:`kaplan_meier` curve (inf if none)."""
    below = np.flatnonzero(s <= 0.5)
    return float(t[below[0]]) if below.size else float("inf")


def median_lifetime(durations, observed) -> float:
    """The smallest t with S(t) <= 1/2 (inf when more than half the links outlive the run)."""
    return median_of_curve(*kaplan_meier(durations, observed))
