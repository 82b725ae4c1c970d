"""What ``reproduce topology`` shares between families is only a shortcut: the same answers."""

import numpy as np
import pytest

import fmnbench as fb
from fmnbench.graphs import topology_links as TL
from fmnbench.metrics.path_stretch import stretches


@pytest.fixture(params=["random", "lattice"])
def points(request):
    if request.param == "lattice":  # ties everywhere
        g = np.arange(9, dtype=np.float64) / 8
        return np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return np.random.default_rng(5).uniform(0, 1, (150, 2))


def per_r(pts, r):
    return [fb.lmst(pts, r), fb.lmst(pts, r, "intersection"), fb.yao(pts, 6, r),
            fb.theta(pts, 6, r), fb.cbtc(pts, r), fb.knn(pts, 6, r),
            fb.knn(pts, 6, r, mutual=True)]


def test_sharing_gives_the_same_graphs_with_one_udg(points, monkeypatch):
    r = 0.2
    alone = per_r(points, r)
    calls = []
    real = TL._udg_lists
    monkeypatch.setattr(TL, "_udg_lists", lambda *a: calls.append(1) or real(*a))
    with TL.sharing():
        together = per_r(points, r)
        with TL.sharing():  # nested: the outer block's memo
            again = fb.yao(points, 6, r)
    assert len(calls) == 1
    for a, b in zip(alone, together, strict=True):
        np.testing.assert_array_equal(a.edges, b.edges)
    np.testing.assert_array_equal(again.edges, alone[2].edges)
    calls.clear()
    fb.yao(points, 6, r), fb.yao(points, 6, r)  # outside: nothing kept
    assert len(calls) == 2
    with TL.sharing():  # other points or another r: computed again
        fb.yao(points, 6, r), fb.yao(points, 6, 0.3), fb.yao(points + 1.0, 6, r)
    assert len(calls) == 5


def test_stretches_equal_one_call_each(points):
    r = 0.25
    udg = fb.rgg(points, r)
    graphs = [fb.lmst(points, r), fb.yao(points, 6, r), fb.restrict(fb.delaunay(points), r),
              fb.delaunay(points),  # longer links than the reference: another scale
              fb.Graph(points, np.zeros((0, 2), dtype=np.int64))]
    for weight in ("length", "power", "hop"):
        for sources in (None, 7):
            together = stretches(graphs, udg, weight=weight, sources=sources, seed=3)
            alone = [fb.stretch(g, udg, weight=weight, sources=sources, seed=3) for g in graphs]
            assert together == alone
    assert stretches([], udg) == []
    with pytest.raises(ValueError, match="same points"):
        stretches([fb.rgg(points[:-1], r)], udg)
