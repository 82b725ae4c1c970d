"""Incremental exit tables after inter-domain failures (fmnbench.routing.border_update) against
the from-scratch border graph (fmnbench.routing.border_tables, the oracle)."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.routing.border_tables import _border_distances, border_tables, live_exits
from fmnbench.routing.border_update import BorderBase, border_base
from fmnbench.routing.hierarchical import wide_area


def _case(seed, n, k, lattice=False):
    rng = np.random.default_rng(seed)
    if lattice:  # many equal hop counts: ties everywhere
        side = int(np.ceil(np.sqrt(n)))
        pts = np.array([(i, j) for i in range(side) for j in range(side)], float)[:n]
        g = fb.rgg(pts, 1.01)
        if not g.n_edges:
            g = fb.rgg(pts, 1.5)
    else:
        pts = rng.random((n, 2))
        g = fb.rgg(pts, fb.connectivity_threshold(pts) * (1.0 + rng.random()))
    k = min(k, n)
    label = rng.permutation(np.r_[np.arange(k), rng.integers(0, k, n - k)])
    return wide_area(g, label, F=1, protect=False), rng


def _same(a, b):
    assert len(a.exits) == len(b.exits)
    for x, y in zip(a.exits, b.exits):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(a.choice, b.choice):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    for x, y in zip(a.cost, b.cost):
        np.testing.assert_array_equal(x, y)  # bit for bit: inf and values


def _scratch(wa, failed):
    live = np.setdiff1d(wa.cross, failed)
    return border_tables(wa, live, np.zeros(len(wa), bool))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(4, 40), k=st.integers(1, 7),
       frac=st.floats(0, 1), lattice=st.booleans(), whole=st.booleans())
def test_incremental_tables_equal_the_scratch_path(seed, n, k, frac, lattice, whole):
    """Random failure sets (inter- and intra-domain links, up to every link between domains):
    the same exits, choices and costs as rebuilding the border graph, in both update modes
    (invalid entries relaxed, or whole columns by Dijkstra)."""
    wa, rng = _case(seed, n, k, lattice)
    pick = rng.random(wa.graph.n_edges) < frac
    failed = np.flatnonzero(pick)
    base = BorderBase(wa, max_invalid=0 if whole else 2000)
    _same(base.tables(failed), _scratch(wa, failed))
    _same(base.tables(np.zeros(0, np.int64)), _scratch(wa, np.zeros(0, np.int64)))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(4, 40), k=st.integers(2, 7),
       n_fail=st.integers(1, 6), lattice=st.booleans())
def test_columns_without_a_removed_tight_link_keep_their_distances(seed, n, k, n_fail,
                                                                   lattice):
    """The lemma the update rests on: after inter-domain failures, the from-scratch distance
    column of a domain T equals the no-failure one bit for bit unless a failed link (x, y) is
    tight for T (D(x, T) + 1 == D(y, T) or the reverse) or a border robot lost its last
    link; and entries the update leaves valid keep their value."""
    wa, rng = _case(seed, n, k, lattice)
    cross = wa.cross
    failed = rng.choice(cross, min(n_fail, cross.size), replace=False) if cross.size else cross
    before = _border_distances(wa, live_exits(wa, cross))
    after = _border_distances(wa, live_exits(wa, np.setdiff1d(cross, failed)))
    base = border_base(wa)
    e = wa.graph.edges[failed]
    ends = wa.graph.edges[np.setdiff1d(cross, failed)]
    dead = np.setdiff1d(np.unique(e), ends)  # border robots left without a link out
    for T in range(len(wa)):
        x, y = before[e[:, 0], T], before[e[:, 1], T]
        # tight up to rounding (Dist = D - 1 is rounded once more than D)
        tight = np.isfinite(x) & np.isfinite(y) & (np.abs(np.abs(x - y) - 1) < 1e-9)
        if not tight.any() and not dead.size:
            np.testing.assert_array_equal(after[:, T], before[:, T])
    down = np.zeros(wa.graph.n_edges + 1, bool)
    down[failed] = True
    D, changed = base.distances(down)
    live = np.unique(np.concatenate([ex[:, 0] for ex in live_exits(
        wa, np.setdiff1d(cross, failed))] + [np.zeros(0, np.int64)]))
    np.testing.assert_array_equal(D[base.pos[live]] - 1.0, after[live])
    np.testing.assert_array_equal(np.sort(changed) if changed is not None else [],
                                  np.flatnonzero(D != base.D))


def test_shipped_scenario_failure_sets_match_the_scratch_path():
    """The routing study's failure sets (F links in every domain and every domain pair) on the
    quick run's scenario robots, for every family: incremental == from scratch, and the state
    built by either path routes the same."""
    from fmnbench.core.seeds import rng
    from fmnbench.experiments.wide_area_study import (
        _domains,
        draw_failures,
        family_graphs,
        load_wide_area_config,
    )
    from fmnbench.motion.scenario import load_scenario

    run = load_wide_area_config(quick=True)["run"]
    scen = load_scenario(run["scenario"])
    pts = scen.sample_robots(run["robots"], rng(run["seed"], "wide_area", 0))
    tree, dom = _domains(pts, scen, run)
    graphs, _ = family_graphs(pts, tree, run, run["families"].split(","))
    gen = np.random.default_rng(3)
    pairs = gen.integers(0, run["robots"], (60, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    for g in graphs.values():
        wa = fb.wide_area(g, dom, F=1, protect=False)
        for _ in range(2):
            failed = draw_failures(wa, 1, gen) + [tuple(map(int, wa.graph.edges[wa.cross[0]]))]
            a, b = wa.state(failed), wa.state(failed, incremental=False)
            _same(a.border, b.border)
            assert a.routes(pairs) == b.routes(pairs)
            # one inter-domain link at a time, as a single failure would arrive
            for k in gen.choice(wa.cross, 5, replace=False):
                _same(border_base(wa).tables(np.array([k])), _scratch(wa, np.array([k])))


def test_only_domains_whose_exits_change_are_timed():
    wa, _ = _case(11, 40, 5)
    base = border_base(wa)
    assert base is border_base(wa)  # built once per WideArea
    t = base.tables(np.zeros(0, np.int64))
    assert not t.local_seconds.any()
    assert all(c is b for c, b in zip(t.choice, base.choice))
    k = wa.cross[0]
    t = base.tables(np.array([k]))
    owners = {int(wa.label[v]) for v in wa.graph.edges[k]}
    assert owners <= set(np.flatnonzero(t.local_seconds > 0).tolist())
    kept = [a for a in range(len(wa)) if t.local_seconds[a] == 0]
    assert all(t.choice[a] is base.choice[a] for a in kept)
