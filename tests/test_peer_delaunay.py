"""Delaunay peers (Triangle, CGAL: optional, skipped when absent) equal to Qhull on
general-position input, and the Gabriel kernel over any triangulation equal to
``proximity.gabriel_edges`` and to the brute-force closed-disk definition (random, lattice
with cocircular ties, repeated points, clusters, degenerate inputs)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fmnbench.core.graph import canonical_edges
from fmnbench.graphs import peer_delaunay as PD
from fmnbench.graphs.proximity import delaunay_edges, gabriel_edges


def _set(edges):
    return set(map(tuple, canonical_edges(np.asarray(edges, dtype=np.int64).reshape(-1, 2))[0]
                   .tolist()))


def _brute_gabriel(p):
    """Pairs of distinct points whose closed diametral disk holds no other point (numpy over
    the third point; the dot product as proximity's, so ties are decided alike)."""
    out = set()
    for i, j in itertools.combinations(range(len(p)), 2):
        a, b = p[i] - p, p[j] - p
        dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
        dot[[i, j]] = 1.0
        if not np.any(dot <= 0.0):
            out.add((i, j))
    return out


def _inputs():
    rng = np.random.default_rng(8)
    return {
        "uniform": rng.random((1500, 2)),
        "lattice": np.array(list(itertools.product(range(25), range(18))), dtype=float),
        "lattice-scaled": 0.37 * np.array(list(itertools.product(range(12), range(12))),
                                          dtype=float) + 5.0,
        "repeated": np.vstack([rng.random((400, 2)), rng.random((400, 2))[:50].repeat(2, 0)]),
        "clusters": np.concatenate([c + 1e-3 * rng.standard_normal((300, 2))
                                    for c in ([0.0, 0.0], [3.0, 1.0], [1.0, 4.0])]),
        "collinear": np.column_stack([np.arange(20.0), 2 * np.arange(20.0)]),
        "two": np.array([[0.0, 0.0], [1.0, 1.0]]),
    }


ENGINES = PD.available_engines()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", list(_inputs()))
def test_gabriel_kernel_gives_todays_gabriel_edges(engine, name):
    p = _inputs()[name]
    if engine == "cgal" and len(p) > 500:
        p = p[:500]  # one Python object per point
    assert _set(PD.gabriel_edges_by(p, engine)) == _set(gabriel_edges(p))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", ["lattice-scaled", "random-small"])
def test_gabriel_kernel_is_the_closed_disk_definition(engine, name):
    rng = np.random.default_rng(3)
    p = {"lattice-scaled": _inputs()["lattice-scaled"],
         "random-small": rng.random((80, 2))}[name]
    assert _set(PD.gabriel_edges_by(p, engine)) == _brute_gabriel(p)


@given(st.lists(st.tuples(st.integers(0, 7), st.integers(0, 7)), min_size=1, max_size=40,
                unique=True))
def test_gabriel_kernel_on_lattice_subsets(cells):
    p = np.asarray(cells, dtype=float)
    for engine in ENGINES:
        if engine == "cgal":
            continue  # slow per call; covered above
        assert _set(PD.gabriel_edges_by(p, engine)) == _set(gabriel_edges(p)) == \
            _brute_gabriel(p)


@pytest.mark.parametrize("engine", [e for e in ("triangle", "cgal")])
def test_peer_delaunay_equals_qhull_in_general_position(engine):
    pytest.importorskip({"triangle": "triangle", "cgal": "CGAL"}[engine])
    p = np.random.default_rng(4).random((2000 if engine == "triangle" else 500, 2))
    assert _set(PD.delaunay_edges_by(p, engine)) == _set(delaunay_edges(p))
    assert PD.delaunay_by(p, engine).n_edges == len(_set(delaunay_edges(p)))


def test_neighbors_from_triangles_match_qhull():
    from scipy.spatial import Delaunay

    d = Delaunay(np.random.default_rng(5).random((300, 2)))
    assert np.array_equal(PD._neighbors(d.simplices.astype(np.int32)), d.neighbors)


def test_unknown_or_missing_engine_says_why(monkeypatch):
    with pytest.raises(ValueError, match="engine must be one of"):
        PD.gabriel_by(np.random.default_rng(0).random((10, 2)), "magic")
    monkeypatch.setattr(PD, "available_engines", lambda: ["qhull"])
    with pytest.raises(ValueError, match="optional package 'triangle'"):
        PD.gabriel_by(np.random.default_rng(0).random((10, 2)), "triangle")
