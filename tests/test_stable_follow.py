"""The stable FMN with following cliques (``cliques="follow"``, the default) against a
plain-Python oracle of its rules (fmnbench/graphs/fmn_follow.py) on small inputs."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Kind
from fmnbench.motion import kinds as motion_kinds


def _leaf_box(tree, b):
    side = float(tree.root_side) / 2.0 ** int(tree.level[b])
    lx = float(tree.root_center[0]) - float(tree.root_side) / 2
    ly = float(tree.root_center[1]) - float(tree.root_side) / 2
    return (lx + (int(tree.ix[b]) + 0.5) * side, ly + (int(tree.iy[b]) + 0.5) * side, side)


def _previous_cliques(g0):
    """{clique: (box, [members])} of the previous FMN: its carried cliques, else its leaves."""
    tree = g0.meta["tree"]
    if "clique_of" in g0.meta:
        of = g0.meta["clique_of"].tolist()
        boxes = [tuple(b) for b in g0.meta["clique_box"].tolist()]
    else:
        of = tree.leaf_of_vertex().tolist()
        boxes = {b: _leaf_box(tree, b) for b in set(of)}
    out = {}
    for u, c in enumerate(of):
        if c >= 0:
            out.setdefault(c, (boxes[c], []))[1].append(u)
    return out


def _oracle_follow(g, g0, h):
    """Rules 1-4 of the following stable FMN: (cliques as frozensets, {edge: kind})."""
    tree = g.meta["tree"]
    x = tree.vertices.tolist()
    w = tree.work_vertices.tolist()
    px = g0.meta["tree"].vertices.tolist()
    if len(px) != len(x):
        px = g0.vertices.tolist()
    n = len(x)
    groups = []  # (box, members)
    taken = set()
    for c in sorted(_previous_cliques(g0).items()):
        (cx, cy, s), members = c[1]
        dx = sum(x[u][0] - px[u][0] for u in members) / len(members)
        dy = sum(x[u][1] - px[u][1] for u in members) / len(members)
        cx, cy = cx + dx, cy + dy
        kept = [u for u in members
                if abs(x[u][0] - cx) <= s * (0.5 + h) and abs(x[u][1] - cy) <= s * (0.5 + h)]
        if len(kept) >= 2:
            groups.append(((cx, cy, s), kept))
            taken.update(kept)
    leaf = tree.leaf_of_vertex().tolist()
    fresh = {}
    for u in range(n):
        if u not in taken:
            fresh.setdefault(leaf[u], []).append(u)
    groups += [(_leaf_box(tree, b), fresh[b]) for b in sorted(fresh)]
    group_of = {u: i for i, (_, m) in enumerate(groups) for u in m}
    edges = {(a, c): Kind.CLIQUE for _, m in groups for i, a in enumerate(m) for c in m[i + 1:]}

    def d2(u, v):
        dx, dy = w[u][0] - w[v][0], w[u][1] - w[v][1]
        return dx * dx + dy * dy

    def length(u, v):
        return float(np.hypot(w[u][0] - w[v][0], w[u][1] - w[v][1]))

    def touch(a, b, grow):
        (ax, ay, sa), (bx, by, sb) = groups[a][0], groups[b][0]
        reach = (sa + sb) * (0.5 + grow)
        return abs(ax - bx) <= reach and abs(ay - by) <= reach

    old = [tuple(e) for e, k in zip(g0.edges.tolist(), g0.kinds) if k == Kind.ADJACENT]
    linked = set()
    for a in range(len(groups)):
        for b in range(a + 1, len(groups)):
            joins = [(u, v) for u, v in old if {group_of[u], group_of[v]} == {a, b}]
            if not (touch(a, b, 0.0) or (joins and touch(a, b, h))):
                continue
            linked |= {a, b}
            close = min((d2(u, v), min(u, v), max(u, v)) for u in groups[a][1]
                        for v in groups[b][1])[1:]
            kept = [(length(u, v), u, v) for u, v in joins
                    if length(u, v) <= (1 + h) * length(*close)]
            edges[min(kept)[1:] if kept else close] = Kind.ADJACENT
    for i, (_, m) in enumerate(groups):
        if len(m) == 1 and i not in linked and n > 1:
            u = m[0]
            v = min((d2(u, v), v) for v in range(n) if v != u)[1]
            edges[(min(u, v), max(u, v))] = Kind.ISOLATED
    return {frozenset(m) for _, m in groups}, edges


def _check(g, g0, h, connect="bridge"):
    cliques, want = _oracle_follow(g, g0, h)
    of = g.meta["clique_of"]
    got_cliques = {frozenset(np.flatnonzero(of == c).tolist()) for c in np.unique(of)}
    assert got_cliques == cliques
    got = {tuple(e): Kind(c) for e, c in zip(g.edges.tolist(), g.kinds)}
    bridges = {e for e, c in got.items() if c == Kind.BRIDGE}
    assert {e: c for e, c in got.items() if c != Kind.BRIDGE} == want
    assert np.array_equal(g.edges, np.unique(g.edges, axis=0))
    comps = nx.number_connected_components(nx.Graph(list(want))) + g.n_nodes - len(
        {u for e in want for u in e})
    assert g.meta["components_paper"] == comps
    if connect == "bridge":
        assert len(bridges) == comps - 1 and nx.is_connected(g.to_networkx())
    else:
        assert not bridges


@st.composite
def _motions(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = draw(st.integers(2, 120))
    p = rng.uniform(-1, 1, (n, 2))
    if draw(st.booleans()):  # two clusters: empty regions, isolated vertices, bridges
        p[: n // 2] = p[: n // 2] * 0.1 + 0.6
    kind = draw(st.sampled_from(["noise", "rotate", "contract"]))
    s = draw(st.sampled_from([0.005, 0.02, 0.1]))
    return (p, kind, s, rng, draw(st.sampled_from([1, 3, 5, 10])),
            draw(st.sampled_from([0.1, 0.25, 0.5])), draw(st.sampled_from(["bridge", "paper"])))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_motions())
def test_follow_rules_against_oracle(case):
    p, kind, s, rng, leaf, h, connect = case
    g0 = fb.fmn(p, leaf_size=leaf, connect=connect)
    for _ in range(3):
        if kind == "rotate":
            c, si = np.cos(0.1), np.sin(0.1)
            p = p @ np.array([[c, si], [-si, c]])
        elif kind == "contract":
            p = p * 0.9
        p = p + rng.normal(0, s, p.shape)
        g = fb.fmn(p, leaf_size=leaf, previous=g0, hysteresis=h, connect=connect)
        assert g.meta["cliques"] == "follow"
        _check(g, g0, h, connect)
        g0 = g


def test_unmoved_points_give_the_plain_fmn_and_options():
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, (600, 2))
    g0 = fb.fmn(p)
    same = fb.fmn(p, previous=g0, hysteresis=0.25)
    assert np.array_equal(same.edges, g0.edges) and np.array_equal(same.kinds, g0.kinds)
    again = fb.fmn(p, previous=same, hysteresis=0.25)  # carried cliques, nothing moved
    assert np.array_equal(again.edges, g0.edges)
    with pytest.raises(ValueError, match="cliques"):
        fb.fmn(p, previous=g0, hysteresis=0.25, cliques="boxes")
    with pytest.raises(ValueError, match="touching"):
        fb.fmn(p, previous=g0, hysteresis=0.25, adjacency="edge")


def test_following_cliques_keep_links_where_grid_cliques_lose_them():
    # rotation about the origin: robots run through grid boxes; following cliques keep them
    frames = list(motion_kinds.frames("rotation", 500, 14, 1))
    surv = {}
    for cliques in ("grid", "follow"):
        g, s = fb.fmn(frames[0].xy), []
        for f in frames[1:]:
            g1 = fb.fmn(f.xy, previous=g, hysteresis=0.25, cliques=cliques)
            s.append(len(g.edge_set() & g1.edge_set()) / g.n_edges)
            g = g1
        surv[cliques] = np.mean(s)
    assert surv["follow"] > surv["grid"] + 0.02 and surv["follow"] > 0.9


def _boxes_case(seed):
    rng = np.random.default_rng(seed)
    g = int(rng.integers(2, 300))
    centre = rng.uniform(-1, 1, (g, 2)) * rng.choice([1.0, 1e-3, 1e3])
    if seed % 3 == 0:  # a lattice of equal boxes: touching exactly at their sides and corners
        k = int(np.ceil(np.sqrt(g)))
        centre = np.stack(np.meshgrid(np.arange(k), np.arange(k)), -1).reshape(-1, 2)[:g] * 0.5
        side = np.full(g, 0.5)
    else:  # mixed octaves, a few large boxes among small ones
        side = np.abs(centre).max() * 2.0 ** -rng.integers(2, 9, g) * rng.uniform(1, 1.9, g)
    if seed % 3 == 1:  # far clusters of other octaves: reaches that miss a bin's cells
        centre[: g // 2] = centre[: g // 2] * 0.01 + np.abs(centre).max() * 5
        side[: g // 2] *= 0.01
    box = np.concatenate([centre, side[:, None]], axis=1).astype(np.float64)
    a, b = np.triu_indices(g, 1)
    pick = rng.random(len(a)) < 0.05
    joined = np.sort(a[pick] * g + b[pick])
    return box, float(rng.choice([0.1, 0.25, 0.5, 1.0])), joined


@pytest.mark.parametrize("seed", range(12))
def test_adjacent_clique_pairs_kernel_against_brute_force_and_kdtree(seed):
    from fmnbench.graphs.fmn_follow import _adjacent_pairs_kdtree, adjacent_clique_pairs

    box, h, joined = _boxes_case(seed)
    g = len(box)
    jset = set(joined.tolist())
    want = []
    for a in range(g):
        for b in range(a + 1, g):
            d = np.abs(box[a, :2] - box[b, :2])
            s = box[a, 2] + box[b, 2]
            if (d <= s * 0.5).all() or ((d <= s * (0.5 + h)).all() and a * g + b in jset):
                want.append((a, b))
    got = adjacent_clique_pairs(box, h, joined)
    assert got.tolist() == [list(p) for p in want]
    assert _adjacent_pairs_kdtree(box, h, joined).tolist() == got.tolist()
    # the joined keys in any order, with repeats (as the following rule passes them)
    rng = np.random.default_rng(seed)
    shuffled = rng.permutation(np.concatenate([joined, joined[: len(joined) // 3]]))
    assert adjacent_clique_pairs(box, h, shuffled).tolist() == got.tolist()


@pytest.mark.parametrize("seed", range(3))
def test_touching_clique_pairs_rows_beyond_the_buffer(seed, monkeypatch):
    """Rows longer than the one-launch buffer (a buffer of 1 pair per clique here, and a
    large low-numbered square touching many small ones) are searched again and put in
    their place: the pairs are still the brute force's, in order."""
    from fmnbench.graphs import fmn_follow

    box, _, _ = _boxes_case(seed)
    big = [*np.median(box[:, :2], axis=0), np.ptp(box[:, :2], axis=0).max() * 0.5]
    box = np.concatenate([[big], box])
    monkeypatch.setattr(fmn_follow, "ROW_CAP", 1)
    g = len(box)
    want = [(a, b) for a in range(g) for b in range(a + 1, g)
            if (np.abs(box[a, :2] - box[b, :2]) <= (box[a, 2] + box[b, 2]) * 0.5).all()]
    got = fmn_follow.touching_clique_pairs(box)
    assert sum(1 for a, _ in want if a == 0) > 1
    assert got.tolist() == [list(p) for p in want]
