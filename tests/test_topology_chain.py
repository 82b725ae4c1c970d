"""The inclusion chain of the topology-control families as hypothesis properties:
MSF ⊆ LMST∩ ⊆ LMST∪ ⊆ RNG = XTC ⊆ Gabriel ⊆ Delaunay ∩ UDG (general position: distinct
squared distances), and MSF ⊆ Yao_k for k >= 6; plus orders of β-skeletons and k-NN graphs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import fmnbench as fb

# integer coordinates (exact squared distances), then scaled: adversarial clusters and lines
coords = st.lists(st.tuples(st.integers(0, 400), st.integers(0, 400)), min_size=3, max_size=40,
                  unique=True)
# three nearly collinear points make Qhull (and so every Delaunay-based family) fall back to the
# path through them, with a PrecisionWarning: still the right graph for these families
pytestmark = pytest.mark.filterwarnings("ignore::fmnbench.core.validate.PrecisionWarning")
radii = st.one_of(st.none(), st.floats(0.02, 1.5))


def _general(pts) -> bool:
    """No two pairs at the same distance (the families' ties then need no order)."""
    d = pts[:, None, :] - pts[None, :, :]
    d2 = (d ** 2).sum(axis=2)[np.triu_indices(len(pts), 1)]
    return len(np.unique(d2)) == len(d2)


def _e(g):
    return set(map(tuple, g.edges.tolist()))


@settings(max_examples=60)
@given(coords, radii)
def test_inclusion_chain_in_general_position(c, r):
    p = np.array(c, dtype=float) / 400.0
    assume(_general(p))
    udg = fb.rgg(p, 10.0 if r is None else r)
    rr = 10.0 if r is None else r
    msf = _e(fb.emst(p, r))
    lmst_i, lmst_u = _e(fb.lmst(p, rr, "intersection")), _e(fb.lmst(p, rr))
    rng, xtc = _e(fb.rng(p, r)), _e(fb.xtc(p, r))
    gab = _e(fb.restrict(fb.gabriel(p), rr))
    dly = _e(fb.restrict(fb.delaunay(p), rr)) & _e(udg)
    assert msf <= lmst_i <= lmst_u <= rng
    assert rng == xtc
    assert rng <= gab <= dly
    for k in (6, 7, 9):
        assert msf <= _e(fb.yao(p, k, r))
    # the MSF spans every component of UDG(r)
    assert fb.n_components(fb.emst(p, r)) == fb.n_components(udg)


@settings(max_examples=40)
@given(coords, radii, st.floats(1.0, 2.0), st.floats(1.0, 2.0))
def test_skeletons_shrink_as_beta_grows(c, r, b1, b2):
    p = np.array(c, dtype=float) / 400.0
    lo, hi = min(b1, b2), max(b1, b2)
    big, small = _e(fb.beta_skeleton(p, lo, r)), _e(fb.beta_skeleton(p, hi, r))
    assert _e(fb.rng(p, r)) <= small <= big <= _e(fb.gabriel(p) if r is None else
                                                 fb.restrict(fb.gabriel(p), r))


@settings(max_examples=40)
@given(coords, radii, st.integers(1, 6))
def test_knn_graphs_nest(c, r, k):
    p = np.array(c, dtype=float) / 400.0
    mutual, either = _e(fb.knn(p, k, r, mutual=True)), _e(fb.knn(p, k, r))
    assert mutual <= either <= _e(fb.knn(p, k + 1, r))
    g = fb.knn(p, k, r)
    if r is None:  # every node has at least min(k, n - 1) links
        assert g.degrees().min() >= min(k, len(p) - 1)
