"""Stretch against networkx all-pairs shortest paths, its reference rules and bad inputs."""

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Graph


def _nx_stretch(g, ref, weight, alpha=2.0, sources=None):
    def w(a, b, d):
        return 1.0 if weight == "hop" else d["length"] ** (alpha if weight == "power" else 1)

    dg = dict(nx.all_pairs_dijkstra_path_length(g.to_networkx(), weight=w))
    dr = dict(nx.all_pairs_dijkstra_path_length(ref.to_networkx(), weight=w))
    ratios = []
    for s in (range(g.n_nodes) if sources is None else sources):
        for t, d in dr[s].items():
            if (t > s if sources is None else t != s):
                ratios.append(dg[s].get(t, math.inf) / d if d > 0 else 1.0)
    return max(ratios), float(np.mean(ratios)), len(ratios)


@pytest.mark.parametrize("weight", ["length", "power", "hop"])
def test_matches_networkx(weight):
    rng = np.random.default_rng(4)
    pts = rng.uniform(0, 1, (70, 2))
    ref = fb.rgg(pts, 0.3)
    for g in (fb.restrict(fb.gabriel(pts), 0.3), fb.restrict(fb.fmn(pts), 0.3)):
        got = fb.stretch(g, weight=weight)
        top, mean, pairs = _nx_stretch(g, ref, weight)
        assert got["exact"] and got["pairs"] == pairs
        assert got["max"] == pytest.approx(top, rel=1e-12)
        assert got["mean"] == pytest.approx(mean, rel=1e-12)
        assert got["max"] >= 1.0 and got["mean"] >= 1.0  # g is a subgraph of UDG(r)


def test_sampled_sources_and_seed():
    rng = np.random.default_rng(5)
    pts = rng.uniform(0, 1, (80, 2))
    g = fb.restrict(fb.gabriel(pts), 0.25)
    a = fb.stretch(g, sources=10, seed=3)
    assert a == fb.stretch(g, sources=10, seed=3)
    src = np.sort(np.random.default_rng(3).choice(80, size=10, replace=False))
    top, mean, pairs = _nx_stretch(g, fb.rgg(pts, 0.25), "length", sources=src.tolist())
    assert not a["exact"] and a["sources"] == 10 and a["pairs"] == pairs
    assert a["max"] == pytest.approx(top) and a["mean"] == pytest.approx(mean)


def test_disconnected_pairs_and_coincident_points():
    pts = np.array([[0, 0], [1, 0], [2, 0], [2, 0]], float)
    ref = Graph.from_edges(pts, [[0, 1], [1, 2], [2, 3]])
    g = Graph.from_edges(pts, [[0, 1], [2, 3]])
    s = fb.stretch(g, ref)
    # pairs (0,1) and (2,3) (zero length, joined in g) have stretch 1; 4 pairs are cut off
    assert s["pairs"] == 6 and s["disconnected"] == 4
    assert s["max"] == math.inf and s["mean"] == math.inf
    assert s["max_connected"] == 1.0 and s["mean_connected"] == 1.0
    assert fb.stretch(ref, ref)["max"] == 1.0


def test_scale_invariant():
    rng = np.random.default_rng(6)
    pts = rng.uniform(0, 1, (50, 2))
    g, ref = fb.gabriel(pts), fb.delaunay(pts)
    base = fb.stretch(g, ref, weight="power", alpha=4)
    big = fb.stretch(Graph(pts * 2.0**600, g.edges), Graph(pts * 2.0**600, ref.edges),
                     weight="power", alpha=4)  # lengths**4 would overflow unnormalised
    assert big["max"] == pytest.approx(base["max"], rel=1e-12)
    assert big["mean"] == pytest.approx(base["mean"], rel=1e-12)


def test_reference_rules_and_bad_inputs():
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 1, (40, 2))
    g = fb.restrict(fb.delaunay(pts), 0.3)
    assert fb.stretch(g) == fb.stretch(g, 0.3) == fb.stretch(g, fb.rgg(pts, 0.3))
    with pytest.raises(ValueError, match="records no radio range"):
        fb.stretch(fb.delaunay(pts))
    with pytest.raises(ValueError, match="same points"):
        fb.stretch(g, fb.rgg(pts[:-1], 0.3))
    with pytest.raises(ValueError, match="weight must be one of"):
        fb.stretch(g, weight="energy")
    with pytest.raises(ValueError, match="distinct"):
        fb.stretch(g, sources=[1, 1])
    with pytest.raises(ValueError, match=r"\[0, 40\)"):
        fb.stretch(g, sources=[40])
    with pytest.raises(ValueError, match="alpha"):
        fb.stretch(g, weight="power", alpha=-1)


@settings(max_examples=25)
@given(st.integers(0, 2**32 - 1), st.floats(0.15, 0.8))
def test_subgraphs_stretch_at_least_one(seed, r):
    rng = np.random.default_rng(seed)
    pts = rng.integers(0, 6, (25, 2)).astype(float)  # lattice: ties and coincident points
    ref = fb.rgg(pts, r * 6)
    keep = rng.random(ref.n_edges) < 0.7
    g = Graph(pts, ref.edges[keep])
    for weight in ("length", "hop"):
        s = fb.stretch(g, ref, weight=weight)
        assert s["max_connected"] >= 1.0 or s["pairs"] == s["disconnected"]
        assert s["mean_connected"] >= 1.0 or s["pairs"] == s["disconnected"]
