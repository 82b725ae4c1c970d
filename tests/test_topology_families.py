"""Topology-control families against brute-force definitions (``tests/topology_brute.py``) on
small random and lattice inputs (ties), plus bad inputs and degenerate cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fmnbench as fb

from . import topology_brute as brute


def _random(seed, n=40):
    return np.random.default_rng(seed).random((n, 2))


def _lattice(m=5, jitter=None):
    x, y = np.meshgrid(np.arange(m), np.arange(m))
    return np.stack([x.ravel(), y.ravel()], axis=1).astype(float)


def _triangular(m=5):
    # integer coordinates of a sheared lattice: many equal distances, collinear triples
    pts = [(2 * i + (j % 2), 2 * j) for i in range(m) for j in range(m)]
    return np.array(pts, dtype=float)


INPUTS = [("random0", _random(0), (None, 0.3)),
          ("random1", _random(1, 30), (None, 0.22)),
          ("lattice", _lattice(), (None, 1.0, 1.5, 2.3)),
          ("sheared", _triangular(), (None, 2.5, 3.0))]
CASES = [(name, r) for name, _, radii in INPUTS for r in radii]
POINTS = {name: p for name, p, _ in INPUTS}


def _edges(g):
    return set(map(tuple, g.edges.tolist()))


def _as_list(p):
    return [tuple(map(float, q)) for q in p]


@pytest.mark.parametrize("name, r", CASES)
def test_spanning_families_match_brute_force(name, r):
    p = POINTS[name]
    q = _as_list(p)
    assert _edges(fb.emst(p, r)) == brute.emst(q, r)
    assert _edges(fb.rng(p, r)) == brute.rng(q, r)
    assert _edges(fb.xtc(p, r)) == brute.xtc(q, r)
    for beta in (1.0, 1.25, 1.5, 2.0):
        assert _edges(fb.beta_skeleton(p, beta, r)) == brute.beta_skeleton(q, beta, r), beta


@pytest.mark.parametrize("name, r", [c for c in CASES if c[1] is not None])
def test_local_families_match_brute_force(name, r):
    p = POINTS[name]
    q = _as_list(p)
    for variant in ("union", "intersection"):
        assert _edges(fb.lmst(p, r, variant)) == brute.lmst(q, r, variant), variant
    for alpha in (2 * math.pi / 3, math.pi / 3, 2.5):
        for sb in (False, True):
            assert _edges(fb.cbtc(p, r, alpha, shrink_back=sb)) == brute.cbtc(q, r, alpha, sb)


@pytest.mark.parametrize("name, r", CASES)
def test_cone_and_knn_families_match_brute_force(name, r):
    p = POINTS[name]
    q = _as_list(p)
    for k in (4, 6, 8):
        assert _edges(fb.yao(p, k, r)) == brute.yao(q, k, r), k
    for k in (3, 6) if name.startswith("random") else (4, 8):
        assert _edges(fb.theta(p, k, r)) == brute.theta(q, k, r), k
    for k in (1, 3, 5):
        for mutual in (False, True):
            assert _edges(fb.knn(p, k, r, mutual)) == brute.knn(q, k, r, mutual), (k, mutual)


def test_unlimited_rows_widen_for_hull_points():
    # a clustered set with far outliers: the nearest-point rows must widen to every point
    rng = np.random.default_rng(5)
    p = np.concatenate([rng.random((30, 2)) * 0.01, [[5.0, 5.0], [-3.0, 4.0], [2.0, -6.0]]])
    q = _as_list(p)
    assert _edges(fb.yao(p, 6)) == brute.yao(q, 6)
    assert _edges(fb.theta(p, 5)) == brute.theta(q, 5)
    assert _edges(fb.knn(p, 20)) == brute.knn(q, 20)
    assert _edges(fb.xtc(p)) == brute.xtc(q)


def test_lmst_unlimited_is_the_emst_and_chain_on_lattice():
    p = _lattice(4)
    assert _edges(fb.lmst(p, None)) == _edges(fb.emst(p))
    mst = _edges(fb.emst(p, 1.5))
    assert mst <= _edges(fb.lmst(p, 1.5, "intersection")) <= _edges(fb.lmst(p, 1.5))


def test_scaling_and_translation_keep_the_graphs():
    p = _random(3, 35)
    for f in (lambda x, s: fb.xtc(x, 0.3 * s), lambda x, s: fb.yao(x, 6, 0.3 * s),
              lambda x, s: fb.lmst(x, 0.3 * s), lambda x, s: fb.cbtc(x, 0.3 * s),
              lambda x, s: fb.knn(x, 3), lambda x, s: fb.emst(x)):
        base = _edges(f(p, 1.0))
        assert _edges(f(p * 2.0**-300, 2.0**-300)) == base
        assert _edges(f(p * 2.0**400, 2.0**400)) == base


def test_repeated_points_hang_off_their_first_occurrence():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    for g in (fb.emst(p), fb.xtc(p), fb.rng(p)):
        e = _edges(g)
        assert (0, 2) in e and (1, 4) in e
        assert not any(2 in x for x in e - {(0, 2)})
    assert _edges(fb.emst(p)) == brute.emst(_as_list(p))
    assert _edges(fb.xtc(p)) == brute.xtc(_as_list(p))


def test_small_and_collinear_inputs():
    for f in (fb.emst, fb.rng, fb.xtc, lambda x: fb.yao(x), lambda x: fb.theta(x),
              lambda x: fb.knn(x, 2), lambda x: fb.lmst(x, 1.0), lambda x: fb.cbtc(x, 1.0),
              lambda x: fb.beta_skeleton(x, 1.5)):
        assert f(np.zeros((0, 2))).n_edges == 0
        assert f(np.array([[0.5, 0.5]])).n_edges == 0
    line = np.stack([np.arange(6.0), 2 * np.arange(6.0)], axis=1)
    path = {(i, i + 1) for i in range(5)}
    for f in (fb.emst, fb.rng, fb.xtc, lambda x: fb.beta_skeleton(x, 1.5)):
        assert _edges(f(line)) == path


@pytest.mark.parametrize("call, message", [
    (lambda p: fb.beta_skeleton(p, 0.5), "beta must be in"),
    (lambda p: fb.beta_skeleton(p, "x"), "beta must be a real"),
    (lambda p: fb.yao(p, 0), "k must be an integer >= 1"),
    (lambda p: fb.theta(p, 2), "k must be an integer >= 3"),
    (lambda p: fb.knn(p, 1.5), "k must be an integer"),
    (lambda p: fb.cbtc(p, None), "cbtc needs a finite radio range"),
    (lambda p: fb.cbtc(p, 1.0, alpha=0), "alpha must be an angle"),
    (lambda p: fb.lmst(p, 1.0, "both"), "variant must be one of"),
    (lambda p: fb.xtc(p, -1.0), "r must be finite and >= 0"),
    (lambda p: fb.emst([[0, np.nan]]), "NaN or infinite"),
])
def test_bad_inputs_raise_one_clear_error(call, message):
    with pytest.raises(ValueError, match=message):
        call(_random(0, 10))
