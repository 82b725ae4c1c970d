"""Local domains: a partition of the robots into maximal tree boxes of at most ``size``."""

from __future__ import annotations

import numpy as np
import pytest

import fmnbench as fb
from fmnbench.routing.domains import augment, induced
from fmnbench.routing.r3_plan import edge_connectivity


@pytest.fixture(scope="module")
def tree():
    pts = np.random.default_rng(5).uniform(-1, 1, (600, 2))
    return fb.quadtree(pts, eps=0.5e-3)


@pytest.mark.parametrize("size", [1, 10, 50, 200, 1000])
def test_domains_partition_and_are_maximal(tree, size):
    dom = fb.local_domains(tree, size=size)
    allv = np.concatenate(dom.members)
    assert np.array_equal(np.sort(allv), np.arange(600))  # each vertex exactly once
    n_in = tree.vertex_end - tree.vertex_start
    for b, m in zip(dom.boxes, dom.members):
        assert m.size == n_in[b]
        assert m.size <= size or tree.is_leaf[b]
        p = tree.parent[b]
        assert p < 0 or n_in[p] > size  # maximal
    k = len(dom) - 1
    np.testing.assert_array_equal(dom.label[dom.members[k]], k)


def test_graph_input_uses_its_tree(tree):
    g = fb.fmn(tree.vertices, tree=tree)
    a, b = fb.local_domains(g, 50), fb.local_domains(tree, 50)
    assert np.array_equal(a.boxes, b.boxes)
    c = fb.local_domains(fb.delaunay(tree.vertices), 50)  # builds a default tree
    assert sum(m.size for m in c.members) == 600


@pytest.mark.parametrize("bad", [0, -3, 2.5, True])
def test_bad_size(tree, bad):
    with pytest.raises(ValueError, match="domain size"):
        fb.local_domains(tree, size=bad)


def test_induced_and_augment(tree):
    g = fb.gabriel(tree.vertices)
    dom = fb.local_domains(tree, 50)
    m = max(dom.members, key=len)
    sub = induced(g, m)
    assert np.array_equal(sub.meta["ids"], m)
    want = {(int(i), int(j)) for i, j in g.edges.tolist() if i in set(m) and j in set(m)}
    got = {(int(m[i]), int(m[j])) for i, j in sub.edges.tolist()}
    assert got == want
    for k in (2, 3):
        aug, added, energy = augment(sub, k)
        assert edge_connectivity(aug) >= k
        assert aug.n_edges == sub.n_edges + len(added)
        d = sub.points[added[:, 0]] - sub.points[added[:, 1]] if len(added) else np.zeros((0, 2))
        assert energy == pytest.approx(float((d ** 2).sum()))
    with pytest.raises(ValueError, match="cannot be 3-edge-connected"):
        augment(fb.Graph.from_edges(np.zeros((3, 2)) + np.arange(3)[:, None], [(0, 1)]), 3)
