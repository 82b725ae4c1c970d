"""The exact hop totals in NumPy (metrics/hop_totals) against the Taichi kernel (bit for bit)
and networkx (the efficiency), and the choice between the two paths."""

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmnbench.core.graph import Graph
from fmnbench.graphs import proximity as B
from fmnbench.kernels import paths
from fmnbench.metrics import hop_totals as H
from fmnbench.metrics import path_efficiency as M


def _lattice(k):
    g = np.arange(k, dtype=np.float64)
    pts = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return B.rgg(pts, 1.0)  # the 4-neighbour grid: many equal keys and distances


def _pieces(seed):  # isolated vertices and several components, duplicated points
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, (600, 2))
    pts[10:20] = pts[0]
    return B.rgg(pts, 0.06)


GRAPHS = [
    ("rgg_511", lambda: B.rgg(np.random.default_rng(0).uniform(-1, 1, (511, 2)), 0.12)),
    ("rgg_512", lambda: B.rgg(np.random.default_rng(1).uniform(-1, 1, (512, 2)), 0.12)),
    ("rgg_513", lambda: B.rgg(np.random.default_rng(2).uniform(-1, 1, (513, 2)), 0.12)),
    ("gabriel_1100", lambda: B.gabriel(np.random.default_rng(3).uniform(-1, 1, (1100, 2)))),
    ("lattice_30", lambda: _lattice(30)),
    ("pieces", lambda: _pieces(4)),
    ("two_points", lambda: Graph.from_edges(np.array([[0.0, 0.0], [1.0, 0.0]]), [[0, 1]])),
    ("coincident", lambda: Graph.from_edges(np.zeros((3, 2)), [[0, 1], [1, 2]])),
]


def test_constants_are_the_kernels():
    assert (H.HBATCH, H.HWORDS, H.KEY_BITS) == (paths.HBATCH, paths.HWORDS, paths.KEY_BITS)


@pytest.mark.parametrize("name, make", GRAPHS)
def test_numpy_totals_are_the_kernels_bit_for_bit(name, make):
    g = make()
    kernel = M._hop_batch_totals(g, "kernel")
    numpy = M._hop_batch_totals(g, "numpy")
    assert numpy.dtype == np.float64 and len(numpy) == -(-g.n_nodes // H.HBATCH)
    assert numpy.tolist() == kernel.tolist()


@pytest.mark.parametrize("name, make", GRAPHS[:6])
def test_numpy_efficiency_matches_networkx(name, make):
    g = make()
    n = g.n_nodes
    eff = math.fsum(M._hop_batch_totals(g, "numpy")) / (n * (n - 1.0))
    assert eff == pytest.approx(nx.global_efficiency(g.to_networkx()), rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 80), st.integers(1, 200), st.integers(0, 2**31 - 1),
       st.sampled_from(["uniform", "grid", "line"]))
def test_property_numpy_totals_equal_kernel(n, m, seed, layout):
    rng = np.random.default_rng(seed)
    if layout == "uniform":
        pts = rng.uniform(-1, 1, (n, 2))
    elif layout == "grid":  # few distinct points: ties in the Morton keys
        pts = rng.integers(0, 3, (n, 2)).astype(np.float64)
    else:  # collinear, one coordinate constant
        pts = np.stack([rng.uniform(0, 1e-300, n), np.zeros(n)], axis=1)
    g = Graph.from_edges(pts, rng.integers(0, n, (m, 2)))
    if g.n_edges == 0:
        return
    assert M._hop_batch_totals(g, "numpy").tolist() == M._hop_batch_totals(g, "kernel").tolist()


def test_bit_counts_without_bitwise_count():
    w = np.random.default_rng(5).integers(0, 2**63, (7, 3)).astype(np.uint64) * np.uint64(3)
    by_bytes = H._BYTE_BITS[w.view(np.uint8)].reshape(7, 3, 8).sum(axis=2)
    want = [[bin(int(x)).count("1") for x in row] for row in w]
    assert by_bytes.tolist() == want
    assert H._bit_counts(w).reshape(7, 3, -1).sum(axis=2).tolist() == want


def test_spatial_labels_bits():
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])
    assert H.spatial_labels(pts, 15).tolist() == [0, 3, 2, 1]  # x bit below y bit
    assert H.spatial_labels(pts).tolist() == H.spatial_labels(pts, 15).tolist()


def test_path_choice(monkeypatch):
    monkeypatch.setattr(M, "_hop_path", {"numpy_s": 0.0, "kernel": False})
    assert M._numpy_hop_first(1000)
    assert not M._numpy_hop_first(M._NUMPY_HOP_MAX + 1)  # large: the kernel
    g = _lattice(8)
    eff = M.efficiency(g, "hop")  # NumPy, and its time counted
    assert M._hop_path["numpy_s"] > 0 and not M._hop_path["kernel"]
    M._hop_path["numpy_s"] = M._NUMPY_HOP_BUDGET_S  # spent: the kernel from now on
    assert not M._numpy_hop_first(100)
    assert M.efficiency(g, "hop") == eff
    assert M._hop_path["kernel"]
    M._hop_path["numpy_s"] = 0.0  # once the kernel has run, it stays
    assert not M._numpy_hop_first(100)


def test_numpy_gives_up_at_its_deadline(monkeypatch):
    # a path of 1500 vertices: 1499 levels; past the budget the kernel finishes the job
    n = 1500
    g = Graph.from_edges(np.stack([np.arange(n), np.zeros(n)], axis=1).astype(float),
                         np.stack([np.arange(n - 1), np.arange(1, n)], axis=1))
    assert H.hop_batch_totals(g.points, g.edges, deadline=0.0) is None
    monkeypatch.setattr(M, "_hop_path", {"numpy_s": 0.0, "kernel": False})
    monkeypatch.setattr(M, "_NUMPY_HOP_BUDGET_S", 1e-3)
    want = M._hop_batch_totals(g, "kernel").tolist()
    M._hop_path["kernel"] = False
    assert M._hop_batch_totals(g).tolist() == want
    assert M._hop_path["kernel"] and M._hop_path["numpy_s"] > 0
