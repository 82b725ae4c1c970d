"""Radio-range measures and connectivity keeping in motion (issue 22)."""

import math

import networkx as nx
import numpy as np
import pytest
import scipy.sparse.linalg as sla
from scipy.spatial.distance import pdist, squareform

from fmnbench.motion import MotionParams, Scenario
from fmnbench.motion.connectivity import (
    components,
    edge_weights,
    fiedler,
    laplacian,
    pair_lengths,
    range_measures,
    sigma_squared,
    udg_pairs,
)
from fmnbench.motion.keep_connected import (
    KeepParams,
    lambda2_forces,
    midpoint_charges,
    msf_links,
    tension_charge,
    tension_pair_forces,
)
from fmnbench.motion.recording import run_motion
from fmnbench.motion.scenario import phi_from_sums

R = 0.2


def _dense_laplacian(x, r):
    d = squareform(pdist(x))
    a = np.where((d <= r) & (d > 0), np.exp(-d ** 2 / (2 * sigma_squared(r))), 0.0)
    np.fill_diagonal(a, 0.0)
    return np.diag(a.sum(1)) - a


def test_sigma_gives_weight_02_at_range():
    assert edge_weights([R], R)[0] == pytest.approx(0.2)
    assert edge_weights([R * 1.0001], R)[0] == 0.0


def test_udg_pairs_brute_force():
    x = np.random.default_rng(1).uniform(0, 1, (200, 2))
    d = squareform(pdist(x))
    i, j = np.nonzero(np.triu(d <= 0.1, 1))
    got = {tuple(p) for p in udg_pairs(x, 0.1)}
    assert got == set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("kind", ["random", "lattice"])
def test_lambda2_against_eigh_and_eigsh(kind):
    rng = np.random.default_rng(2)
    if kind == "random":
        x = rng.uniform(0, 1, (600, 2))
        r = 0.12
    else:  # ties: many links exactly at d = r
        x = np.stack(np.meshgrid(np.arange(24) * 0.0625, np.arange(20) * 0.0625),
                     -1).reshape(-1, 2)
        r = 0.0625
    pairs = udg_pairs(x, r)
    assert components(len(x), pairs)[0] == 1
    lap = laplacian(len(x), pairs, edge_weights(pair_lengths(x, pairs), r))
    dense = _dense_laplacian(x, r)
    assert np.abs(lap.toarray() - dense).max() < 1e-12
    w = np.linalg.eigh(dense)[0]
    ref = sla.eigsh(lap.tocsc(), k=2, sigma=-1e-3, which="LM")[0].max()
    lam, v = fiedler(lap)  # cold
    assert lam == pytest.approx(w[1], rel=1e-6) and lam == pytest.approx(ref, rel=1e-6)
    assert np.linalg.norm(lap @ v - lam * v) < 1e-4 * lam and abs(v.sum()) < 1e-6
    # warm start from a perturbed Fiedler vector (the next step's situation)
    lam2, v2 = fiedler(lap, v + 0.05 * rng.standard_normal(len(v)) / math.sqrt(len(v)))
    assert lam2 == pytest.approx(w[1], rel=1e-6)


def test_range_measures_disconnected_and_cut_off():
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 0.3, (50, 2))
    b = rng.uniform(0, 0.1, (7, 2)) + 5.0
    m = range_measures(np.concatenate([a, b]), R)
    k = nx.number_connected_components(nx.Graph(list(map(tuple, udg_pairs(a, R)))))
    assert k == 1
    assert not m.connected and m.n_components == 2 and m.cut_off == 7 and m.lambda2 == 0.0


def test_tension_charge_reproduces_ji_egerstedt_on_a_pair():
    from fmnbench import fmm

    rng = np.random.default_rng(4)
    for _ in range(5):
        d = rng.uniform(0.01, 0.195)
        th = rng.uniform(0, 2 * np.pi)
        x = np.array([[0.1, -0.2], [0.1 + d * np.cos(th), -0.2 + d * np.sin(th)]])
        links = np.array([[0, 1]])
        je = tension_pair_forces(x, links, R, gain=0.7)
        # analytic gradient of V = k d^2 / (R - d)
        dv = 0.7 * (2 * d * (R - d) + d * d) / (R - d) ** 2
        u = (x[0] - x[1]) / d
        assert np.allclose(je[0], -dv * u, rtol=1e-12) and np.allclose(je[1], dv * u)
        # the charge form: q(d) log d between the robots gives -q (x_i - x_j) / d^2
        q = tension_charge(d, R)
        assert np.allclose(-0.7 * q * (x[0] - x[1]) / d ** 2, je[0], rtol=1e-12)
        # the tether's midpoint charge, evaluated by the FMM, on the pair
        mid, c = midpoint_charges(x, links, R, gain=0.7)
        res = fmm(mid, c, targets=x, eps=1e-10)
        force = -phi_from_sums(res.potential, res.gradient)[1]
        assert np.allclose(force, je, rtol=1e-8, atol=1e-12)


def test_msf_links_is_a_minimum_spanning_forest():
    x = np.random.default_rng(5).uniform(0, 1, (150, 2))
    pairs = udg_pairs(x, 0.12)
    d = pair_lengths(x, pairs)
    got = msf_links(len(x), pairs, d)
    g = nx.Graph()
    g.add_nodes_from(range(len(x)))
    g.add_weighted_edges_from((int(i), int(j), float(w)) for (i, j), w in zip(pairs, d))
    ref = nx.minimum_spanning_tree(g)
    assert len(got) == ref.number_of_edges()
    assert pair_lengths(x, got).sum() == pytest.approx(ref.size(weight="weight"), rel=1e-12)


def test_lambda2_gradient_matches_finite_differences():
    x = np.random.default_rng(6).uniform(0, 0.5, (40, 2))
    pairs = udg_pairs(x, R)
    assert components(len(x), pairs)[0] == 1
    f, lam, _ = lambda2_forces(x, R, gain=1.0, eps=0.0)

    def lam2(y):
        return np.linalg.eigh(_dense_laplacian(y, R))[0][1]

    # the law is csch^2(lambda_2) times the gradient of lambda_2 (weights frozen at the cut-off)
    h, i = 1e-6, 7
    for a in range(2):
        yp, ym = x.copy(), x.copy()
        yp[i, a] += h
        ym[i, a] -= h
        g = (lam2(yp) - lam2(ym)) / (2 * h)
        assert f[i, a] == pytest.approx(g / math.sinh(lam) ** 2, rel=1e-5)


# ---- the two-group bridge case ------------------------------------------------------------------


def _two_groups():
    """Two clusters of 12 robots each, 0.6 apart, joined by a chain of robots 0.15 apart (one
    bridge of UDG(0.2)), with two goals pulling the clusters apart."""
    rng = np.random.default_rng(7)
    left = rng.uniform(-0.05, 0.05, (12, 2)) + [-0.3, 0.0]
    right = rng.uniform(-0.05, 0.05, (12, 2)) + [0.3, 0.0]
    chain = np.column_stack([np.array([-0.15, 0.0, 0.15]), np.zeros(3)])
    x = np.concatenate([left, chain, right])
    sc = Scenario.from_goals_and_obstacles([[-0.9, 0.0], [0.9, 0.0]], [-3.0, -3.0],
                                           np.zeros((0, 2)), np.zeros(0), bounds=(-1.0, 1.0))
    return sc, x


@pytest.mark.parametrize("method,stays", [("none", False), ("tether", True),
                                          ("ji-egerstedt", True)])
def test_two_groups_bridge(method, stays):
    sc, x = _two_groups()
    assert range_measures(x, R).connected
    run = run_motion(sc, x, MotionParams(dt=0.05), steps=60, record_every=1,
                     keep=KeepParams(method=method, range=R, gain=0.05))
    conn = [r["udg_connected"] for r in run.records]
    assert all(conn) is stays
    if stays:
        assert max(r["udg_cut_off"] for r in run.records) == 0


@pytest.mark.parametrize("method,links,taut", [("tether", "rfmn", 0.5), ("tether", "msf", 0.0),
                                               ("ji-egerstedt", "rfmn", 0.5)])
def test_guard_holds_under_large_time_steps(method, links, taut):
    sc, x = _two_groups()
    kp = KeepParams(method=method, range=R, gain=0.05, links=links, taut=taut)
    seen = []

    def check(rec, res):
        seen.append(rec["udg_connected"])

    run = run_motion(sc, x, MotionParams(dt=1.0, mode="gradient", max_speed=0.5), steps=25,
                     keep=kp, on_record=check)
    assert all(seen) and len(seen) == 26
    assert sum(r["guard_held"] for r in run.records) > 0  # the guard did work


def test_keep_params_errors():
    with pytest.raises(ValueError, match="keep_connected must be one of"):
        KeepParams(method="magnet")
    with pytest.raises(ValueError, match="range"):
        KeepParams(method="tether", range=-1.0)
    with pytest.raises(ValueError, match="keep_taut must be in"):
        KeepParams(method="tether", taut=1.0)
    from fmnbench.motion import load_motion_config

    with pytest.raises(ValueError, match="needs a radio range"):
        load_motion_config(keep_connected="tether")


# ---- the incremental protected forest ------------------------------------------------------------


def _forest_case(seed):
    from fmnbench.graphs.proximity import delaunay_edges, emst_edges

    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 1, (300, 2))
    old = emst_edges(x)
    old = old[pair_lengths(x, old) <= 0.12]
    y = x + rng.normal(0, 0.01, x.shape)  # one step later
    return y, old, delaunay_edges(y)


@pytest.mark.parametrize("seed", [11, 12])
def test_refresh_forest_with_taut_zero_is_the_msf(seed):
    from fmnbench.motion.protected_links import refresh_forest

    y, old, cand = _forest_case(seed)
    r, entry = 0.12, 0.108
    got, d = refresh_forest(y, old, cand, r, entry, taut=0.0)
    pool = np.concatenate([old[pair_lengths(y, old) <= r], cand[pair_lengths(y, cand) <= entry]])
    ref = msf_links(len(y), pool, pair_lengths(y, pool))
    assert {tuple(e) for e in np.sort(got, axis=1)} == {tuple(e) for e in ref}
    assert np.allclose(d, pair_lengths(y, got), rtol=0, atol=0)


@pytest.mark.parametrize("seed", [13, 14])
def test_refresh_forest_keeps_relaxed_links_and_the_components(seed):
    from fmnbench.motion.protected_links import refresh_forest

    y, old, cand = _forest_case(seed)
    r, entry, taut = 0.12, 0.108, 0.5
    got, d = refresh_forest(y, old, cand, r, entry, taut)
    g = nx.Graph()
    g.add_nodes_from(range(len(y)))
    g.add_edges_from(map(tuple, got))
    assert nx.is_forest(g) and np.all(d <= r) and np.allclose(d, pair_lengths(y, got))
    relaxed = {tuple(e) for e in np.sort(old[pair_lengths(y, old) <= taut * r], axis=1)}
    assert relaxed <= {tuple(e) for e in np.sort(got, axis=1)}
    # the components: those of the old links and the candidates within the entry range
    h = nx.Graph()
    h.add_nodes_from(range(len(y)))
    h.add_edges_from(map(tuple, old[pair_lengths(y, old) <= r]))
    h.add_edges_from(map(tuple, cand[pair_lengths(y, cand) <= entry]))
    assert {frozenset(c) for c in nx.connected_components(g)} == \
        {frozenset(c) for c in nx.connected_components(h)}
    # taut links are replaced only by shorter ones: no longer in total than the old forest
    kept = old[pair_lengths(y, old) <= r]
    if len(got) == len(kept):
        assert pair_lengths(y, got).sum() <= pair_lengths(y, kept).sum() + 1e-12
