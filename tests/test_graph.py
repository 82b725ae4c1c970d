"""The plain-types layer: Kind codes, the Graph invariants."""

import numpy as np
import pytest

import fmnbench as fb
from fmnbench.core.graph import KIND_NAMES, Kind


def test_kind_codes_labels_and_header():
    assert [int(k) for k in Kind] == [0, 1, 2, 3]
    assert [k.label for k in Kind] == ["clique", "adjacent", "isolated", "bridge"]
    assert KIND_NAMES == ("clique", "adjacent", "isolated", "bridge")
    assert Kind.header() == "kind(0=clique;1=adjacent;2=isolated;3=bridge)"
    assert fb.Kind is Kind and Kind(np.int8(3)) is Kind.BRIDGE


def test_kind_names_and_counts():
    p = np.array([[0, 0], [1, 0], [0, 1.0]])
    g = fb.Graph.from_edges(p, [[0, 1], [1, 2]], kinds=[Kind.CLIQUE, Kind.BRIDGE])
    assert g.kind_names() == ["clique", "bridge"]
    assert g.kind_counts() == {"clique": 1, "adjacent": 0, "isolated": 0, "bridge": 1}


P3 = np.array([[0, 0], [1, 0], [0, 1.0]])


@pytest.mark.parametrize(
    "edges, kinds, match",
    [
        (np.array([[1, 0]]), None, "i < j"),
        (np.array([[0, 0]]), None, "i < j"),
        (np.array([[1, 2], [0, 1]]), None, "sorted"),
        (np.array([[0, 1], [0, 1]]), None, "unique"),
        (np.array([[0, 3]]), None, r"\[0, 3\)"),
        (np.array([[-1, 1]]), None, r"\[0, 3\)"),
        (np.array([[0, 1]], np.int32), None, "int64"),
        (np.array([0, 1]), None, r"\(E, 2\)"),
        (np.array([[0, 1]]), np.array([0]), "int8"),
        (np.array([[0, 1]]), np.array([0, 0], np.int8), r"\(1,\)"),
        (np.array([[0, 1]]), np.array([4], np.int8), "Kind codes"),
    ],
)
def test_graph_refuses_non_canonical_edges(edges, kinds, match):
    with pytest.raises(ValueError, match=match):
        fb.Graph(P3, edges, kinds)


def test_from_edges_canonicalises():
    g = fb.Graph.from_edges(P3, [[2, 1], [1, 0], [0, 1], [2, 2]], kinds=[2, 1, 0, 3])
    assert g.edges.tolist() == [[0, 1], [1, 2]] and g.kinds.tolist() == [0, 2]
    with pytest.raises(ValueError, match=r"\[0, 3\)"):
        fb.Graph.from_edges(P3, [[0, 5]])


def test_arrays_round_trip(tmp_path):
    g = fb.Graph.from_edges(P3, [[0, 1], [1, 2]], kinds=[1, 0], name="FMN")
    d = g.to_arrays("fmn")
    assert sorted(d) == ["fmn_edges", "fmn_kinds"]
    np.savez(tmp_path / "g.npz", **d)
    h = fb.Graph.from_arrays(np.load(tmp_path / "g.npz"), "fmn", P3, "FMN")
    assert np.array_equal(h.edges, g.edges) and np.array_equal(h.kinds, g.kinds)
    assert h.name == "FMN" and h.n_nodes == 3
    plain = fb.Graph.from_edges(P3, [[0, 2]])
    assert list(plain.to_arrays("d")) == ["d_edges"]
    assert fb.Graph.from_arrays(plain.to_arrays("d"), "d", P3).kinds is None


def test_graph_is_frozen_with_read_only_arrays():
    import dataclasses

    pts = P3.copy()
    g = fb.Graph.from_edges(pts, [[0, 1], [1, 2]], kinds=[0, 1])
    for a in (g.points, g.edges, g.kinds):
        assert not a.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.kinds = None
    assert pts.flags.writeable  # the caller's array is not frozen
    h = dataclasses.replace(g, kinds=None)
    assert h.kinds is None and np.array_equal(h.edges, g.edges)
    with pytest.raises(ValueError, match="i < j"):
        dataclasses.replace(g, edges=g.edges[:, ::-1].copy())


@pytest.mark.parametrize("n", [1, 2, 7, 120])
def test_csr_is_the_arcs_sorted_by_row_then_column(n):
    # the definition: both arcs of every edge, lexsorted (what csr() did before arc_csr)
    p = np.random.default_rng(n).uniform(0, 1, (n, 2))
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0)), -1).reshape(-1, 2)
    for g in (fb.rgg(p, 0.4), fb.rgg(grid, 1.0), fb.Graph(p, np.zeros((0, 2), np.int64))):
        e = g.edges
        src, dst = np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])
        order = np.lexsort((dst, src))
        indptr, indices, w = g.csr(weighted=True)
        np.testing.assert_array_equal(indptr, np.r_[0, np.cumsum(np.bincount(
            src, minlength=g.n_nodes))])
        np.testing.assert_array_equal(indices, dst[order])
        np.testing.assert_array_equal(w, np.concatenate([g.lengths()] * 2)[order])
        _, _, edge = g.arc_csr()
        rows = np.repeat(np.arange(g.n_nodes), np.diff(indptr))
        np.testing.assert_array_equal(np.sort(e[edge], axis=1),
                                      np.sort(np.stack([rows, indices], 1), axis=1))
        assert indptr.dtype == indices.dtype == edge.dtype == np.int64


def _long_canonical(rng, n: int, m: int) -> np.ndarray:
    """m distinct canonical rows on n vertices, sorted (canonical_edges as the oracle)."""
    from fmnbench.core.graph import canonical_edges

    e = canonical_edges(rng.integers(0, n, size=(int(m * 1.3), 2)))[0]
    assert len(e) >= m
    return np.ascontiguousarray(e[:m])


def _whole_array_error(points, edges, kinds):
    """The message of the whole-array rule (blocks off: a list shorter than a block)."""
    from fmnbench.core import graph as G

    keep = G._CHECK_BLOCK
    G._CHECK_BLOCK = len(edges) + 1
    try:
        G._check_canonical(points, edges, kinds)
    except ValueError as exc:
        return str(exc)
    finally:
        G._CHECK_BLOCK = keep
    return None


@pytest.mark.parametrize("seed", [0, 1])
def test_long_edge_lists_checked_in_blocks_like_the_whole_array(seed):
    from fmnbench.core.graph import _CHECK_BLOCK

    rng = np.random.default_rng(seed)
    n, m = 3000, 4 * _CHECK_BLOCK + 123  # threaded blocks, a short last one
    pts = rng.uniform(size=(n, 2))
    good = _long_canonical(rng, n, m)
    kinds = rng.integers(0, 4, size=m).astype(np.int8)
    assert len(fb.Graph(pts, good, kinds).edges) == m  # accepted, with and without kinds
    assert len(fb.Graph(pts, good).edges) == m
    # breaches at the blocks' borders (the row shared by two blocks) and inside them
    rows = [0, 1, _CHECK_BLOCK - 1, _CHECK_BLOCK, 2 * _CHECK_BLOCK, m - 2, m - 1,
            int(rng.integers(1, m - 1))]
    for r in rows:
        for breach in ("swap", "loop", "dup_prev", "negative", "high", "kind"):
            e, k = good.copy(), kinds.copy()
            if breach == "swap":
                e[r] = e[r, ::-1]
            elif breach == "loop":
                e[r, 1] = e[r, 0]
            elif breach == "dup_prev":
                e[r] = e[r - 1] if r > 0 else e[1]
            elif breach == "negative":
                e[r, 0] = -1
            elif breach == "high":
                e[r, 1] = n
            else:
                k[r] = 4
            want = _whole_array_error(pts, e, k)
            assert want is not None, (r, breach)
            with pytest.raises(ValueError) as got:
                fb.Graph(pts, e, k)
            assert str(got.value) == want, (r, breach)
