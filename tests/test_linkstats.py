"""Link lifetimes with censoring, against a hand-made sequence."""

import numpy as np

from fmnbench.motion.linkstats import LinkTracker, jaccard, kaplan_meier, median_lifetime


def test_lifetimes_and_censoring_by_hand():
    # steps: 0: {1,2,3}  1: {1,3,4}  2: {1,4}  3: {1,5}
    tr = LinkTracker()
    kept = [tr.update(np.array(keys)) for keys in ([1, 2, 3], [1, 3, 4], [1, 4], [1, 5])]
    assert kept == [0, 2, 2, 1]  # the links found again at each step
    d, obs = tr.lifetimes()
    got = sorted(zip(d.tolist(), obs.tolist()))
    # 2 lived 1 step, 3 lived 2, 4 lived 2 (ended); 1 is 4 steps and 5 is 1 step, censored
    assert got == sorted([(1, True), (2, True), (2, True), (4, False), (1, False)])
    t, s = kaplan_meier(d, obs)
    # at t=1: 5 at risk, 1 ended -> 4/5; at t=2: 3 at risk (lifetimes >= 2), 2 ended -> x 1/3
    assert np.allclose(t, [1, 2]) and np.allclose(s, [0.8, 0.8 / 3])
    assert median_lifetime(d, obs) == 2.0


def test_all_censored_and_jaccard():
    tr = LinkTracker()
    tr.update(np.array([3, 7]))
    tr.update(np.array([3, 7]))
    d, obs = tr.lifetimes()
    assert d.tolist() == [2, 2] and not obs.any()
    assert median_lifetime(d, obs) == float("inf")
    assert jaccard(np.array([1, 2]), np.array([2, 3])) == 1 / 3
    assert jaccard(np.zeros(0, np.int64), np.zeros(0, np.int64)) == 1.0


def test_tracker_matches_a_dictionary_oracle():
    """Random link sets over many steps (some links censored): every lifetime, in order of
    the tracker's output, is a per-link dictionary's."""
    rng = np.random.default_rng(11)
    tr = LinkTracker()
    born, ended, cut = {}, [], []
    for step in range(40):
        keys = np.unique(rng.integers(0, 60, int(rng.integers(0, 40))))
        gone = rng.integers(0, 60, 5) if step % 3 == 0 else None
        tr.update(keys, censored=gone)
        now = set(keys.tolist())
        for k in sorted(born):
            if k not in now:
                (cut if gone is not None and k in set(gone.tolist()) else ended).append(
                    step - born.pop(k))
        for k in now:
            born.setdefault(k, step)
    d, obs = tr.lifetimes()
    running = [40 - born[k] for k in sorted(born)]
    assert d.tolist() == ended + cut + running
    assert obs.tolist() == [True] * len(ended) + [False] * (len(cut) + len(running))


def test_kaplan_meier_equals_the_factor_by_factor_product():
    """The one-sort curve against the definition: per distinct ended lifetime t, a pass over
    every lifetime for those at risk (>= t) and those ended at t, multiplied in order."""
    rng = np.random.default_rng(4)
    for n in (1, 7, 500):
        d = rng.integers(1, 30, n)
        obs = rng.random(n) < 0.6
        times = np.unique(d[obs])
        want, s = [], 1.0
        for t in times:
            s *= 1.0 - int(np.count_nonzero((d == t) & obs)) / int(np.count_nonzero(d >= t))
            want.append(s)
        t_got, s_got = kaplan_meier(d, obs)
        assert t_got.tolist() == times.tolist()
        assert s_got.tolist() == want  # bit for bit
        below = [t for t, v in zip(times, want) if v <= 0.5]
        assert median_lifetime(d, obs) == (float(below[0]) if below else float("inf"))
    t, s = kaplan_meier(np.array([2, 3]), np.array([False, False]))
    assert t.size == 0 and s.size == 0 and median_lifetime([2, 3], [False, False]) == np.inf
