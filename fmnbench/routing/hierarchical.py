"""Hierarchical (wide-area) routing above the local domains, protected by R3 inside each domain.

The paper's Remark pairs R3 inside a local domain with "a separate (perhaps similar) routing
protocol to handle wide-area network traffic". This module is that protocol:

* **domains** are :func:`fmnbench.local_domains`'s boxes; a *border robot* has a link into
  another domain. The exits (``domain_metric``): ``"border"`` (default) takes, per target
  domain T, the live link out of the domain that starts a fewest-robot-hop path to T, from
  the *border graph* (border robots; inter-domain links and intra-domain border-to-border hop
  distances; :mod:`fmnbench.routing.border_tables`). ``"hops"`` / ``"centroid"`` route over
  the *domain graph* H (one node per domain, one edge per pair of domains joined by a live
  link; fewest domain hops or centroid distance) to the next domain N and then to the nearest
  exit into N ("hot potato"). Measured on 1000 scenario robots, domains of <= 50, no failures,
  direct delivery to a neighbour on (``python bench/bench_wide_area_stretch.py --steps
  0,60,120 --metrics border,hops``): mean hop stretch against flat shortest paths 1.02-1.05
  (border) against 1.21-1.33 (hops) at step 0, 1.01-1.09 against 1.15-1.49 on the motion
  snapshots (steps 60, 120).
* **augmentation**: a domain whose induced subgraph is not (F+1)-edge-connected gets the
  shortest non-links that make it so (:func:`fmnbench.routing.domains.augment`; a domain of
  n <= F+1 robots can only become complete, k = n-1); a pair of adjacent domains joined by fewer
  than F+1 links gets its shortest missing cross pairs. Both are listed with their energy Σd².
* **routing state** of a robot in domain A: a next hop to each other robot of A (|A| - 1
  entries) and one entry per other domain T ((K - 1) entries): its exit towards T (border
  metric), or H's next domain N towards T and the hop distance to A's nearest border robot
  with a live link into N. R3 adds its protection split ratios (counted apart).
* **forwarding** of a packet for t at robot u in A: in t's domain, the next hop to t inside A;
  elsewhere towards u's exit (or the nearest live exit into N), and across it. Each hop
  strictly lowers either the hop distance inside a domain or the distance to t's domain
  (border graph, or H), so the base route has no loop and ends at t.
* **failures**: inside a domain R3 keeps the base tables and sends a packet that meets a failed
  arc e along e's protection flow ξ_e (R3's rule, :mod:`fmnbench.routing.r3_plan`, replayed
  over the failures in order; a packet takes the fewest-hop path in ξ_e's support and meets
  later failures the same way). A failed inter-domain link only changes the exits: with the
  border metric, the no-failure border graph's distances are updated where a failed link
  carried a shortest path (domain level, timed as ``domain_seconds``), then the exit tables
  of the domains whose chosen exits failed or got longer (local;
  :mod:`fmnbench.routing.border_update`; ``state(failed, incremental=False)`` rebuilds
  everything, the same tables); with H, the domain
  recomputes its exit distances (local) and H changes only when a domain pair loses all its
  links (its next-domain tables are recomputed, K nodes). The walk a detour makes can
  revisit a robot; the route reported is that walk with its loops cut (``walk_hops`` keeps the
  transmissions).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.graph import Graph
from .domains import Domains, augment, induced
from .r3_plan import _DEAD, R3Plan, _reroute, edge_connectivity, r3, uniform_demand
from .walks import cut_loops

__all__ = ["WideArea", "WideAreaState", "wide_area", "cut_loops"]

#: Flows below this count as outside a protection flow's support.
_SUPPORT = 1e-12


@dataclass(frozen=True, eq=False)
class DomainTables:
    """One domain: its robots ``ids`` (global, ascending), the routed graph induced on them
    (local numbering), hop distances inside it, neighbour lists and the R3 plan (None when the
    domain has < 3 robots or is not (F+1)-edge-connected)."""

    ids: np.ndarray
    graph: Graph
    hops: np.ndarray
    nbrs: tuple
    plan: R3Plan | None
    lam: int  # edge connectivity of the routed (augmented) subgraph
    refused: bool = False  # the domain's R3 LP exceeded max_variables: no plan


def _hops(graph: Graph) -> np.ndarray:
    from scipy.sparse.csgraph import shortest_path

    if graph.n_edges == 0:
        h = np.full((graph.n_nodes, graph.n_nodes), np.inf)
        np.fill_diagonal(h, 0.0)
        return h
    return shortest_path(graph.to_scipy(), unweighted=True, directed=False)


def _neighbours(graph: Graph) -> tuple:
    indptr, idx, _ = graph.csr()
    return tuple(idx[indptr[v]:indptr[v + 1]] for v in range(graph.n_nodes))


def _cross_augment(points, label, edges, F):
    """Shortest missing cross pairs for adjacent domain pairs joined by < F+1 links. Returns
    (added (A, 2), short (P, 3): domain a, domain b, links before)."""
    la, lb = label[edges[:, 0]], label[edges[:, 1]]
    cross = la != lb
    lo, hi = np.minimum(la, lb)[cross], np.maximum(la, lb)[cross]
    pairs, counts = np.unique(np.column_stack([lo, hi]), axis=0, return_counts=True)
    have = set(map(tuple, edges[cross].tolist()))
    added, short = [], []
    for (a, b), c in zip(pairs.tolist(), counts.tolist()):
        if c >= F + 1:
            continue
        short.append((a, b, c))
        ma, mb = np.flatnonzero(label == a), np.flatnonzero(label == b)
        i, j = np.repeat(ma, mb.size), np.tile(mb, ma.size)
        d = np.hypot(*(points[i] - points[j]).T)
        got = 0
        for o in np.argsort(d, kind="stable"):
            e = (int(min(i[o], j[o])), int(max(i[o], j[o])))
            if e in have:
                continue
            added.append(e)
            got += 1
            if c + got >= F + 1:
                break
    return (np.array(added, np.int64).reshape(-1, 2), np.array(short, np.int64).reshape(-1, 3))


def _labels(domains, n: int):
    """(label (N,), members per domain) of a :class:`Domains` or of an (N,) array of domain
    labels 0..K-1 (every label used)."""
    if isinstance(domains, Domains):
        label, members = np.asarray(domains.label, np.int64), tuple(domains.members)
    else:
        label = np.asarray(domains)
        if label.shape != (n,) or not np.issubdtype(label.dtype, np.integer):
            raise ValueError(f"domains must come from fb.local_domains or be {n} integer "
                             f"labels; got {type(domains).__name__} of shape "
                             f"{getattr(label, 'shape', None)}")
        label = label.astype(np.int64)
        K = int(label.max()) + 1 if n else 0
        if n and (label.min() < 0 or np.bincount(label, minlength=K).min() == 0):
            raise ValueError("domain labels must be 0..K-1 with every label used")
        members = tuple(np.flatnonzero(label == k) for k in range(K))
    if label.size != n:
        raise ValueError(f"domains cover {label.size} robots but the graph has {n}")
    return label, members


def _energy(points, edges) -> float:
    d = points[edges[:, 0]] - points[edges[:, 1]]
    return float((d ** 2).sum())


class WideArea:
    """The hierarchical routing of one graph over its domains (module docstring); build with
    :func:`wide_area`, then ``state(failed)`` reconfigures after link failures."""

    def __init__(self, graph: Graph, domains: Domains, F: int, capacity: float, load: float,
                 augment_links: bool = True, protect: bool = True,
                 max_variables: int | None = None, domain_metric: str = "border",
                 direct: bool = True):
        if domain_metric not in ("border", "hops", "centroid"):
            raise ValueError(f"domain_metric must be 'border', 'hops' or 'centroid'; got "
                             f"{domain_metric!r}")
        self.domain_metric, self.direct = domain_metric, bool(direct)
        t0 = time.perf_counter()
        self.original, self.domains, self.F = graph, domains, int(F)
        label, members = _labels(domains, graph.n_nodes)
        self.label, self.members = label, members
        pts = graph.points
        intra = []
        if augment_links:
            for m in members:
                sub = induced(graph, m)
                k = min(self.F + 1, m.size - 1)
                if k >= 1 and edge_connectivity(sub) < k:
                    _, add, _ = augment(sub, k)
                    intra.append(m[add])
        self.added_intra = (np.vstack(intra) if intra else np.zeros((0, 2), np.int64))
        edges = np.vstack([graph.edges, self.added_intra])
        if augment_links:
            self.added_inter, self.short_pairs = _cross_augment(pts, label, edges, self.F)
        else:
            self.added_inter = np.zeros((0, 2), np.int64)
            self.short_pairs = _cross_augment(pts, label, edges, self.F)[1]
        self.graph = Graph.from_edges(pts, np.vstack([edges, self.added_inter]),
                                      name=graph.name, meta={})
        self.energy_intra = _energy(pts, self.added_intra)
        self.energy_inter = _energy(pts, self.added_inter)
        self.augment_seconds = time.perf_counter() - t0
        t1 = time.perf_counter()
        tables = []
        for m in members:
            sub = induced(self.graph, m)
            lam = edge_connectivity(sub) if m.size >= 2 else 0
            plan, refused = None, False
            if protect and m.size >= 3 and lam >= self.F + 1:
                try:
                    plan = r3(sub, uniform_demand(m.size, load), F=self.F, capacity=capacity,
                              **({} if max_variables is None else
                                 {"max_variables": max_variables}))
                except ValueError as err:
                    if "R3 LP too large" not in str(err):
                        raise
                    refused = True
            tables.append(DomainTables(m, sub, _hops(sub), _neighbours(sub), plan, lam,
                                       refused))
        self.tables = tuple(tables)
        self.plan_seconds = time.perf_counter() - t1
        self.local = np.empty(graph.n_nodes, np.int64)  # a robot's index inside its domain
        for m in members:
            self.local[m] = np.arange(m.size)
        e = self.graph.edges
        la, lb = label[e[:, 0]], label[e[:, 1]]
        self.cross = np.flatnonzero(la != lb)  # inter-domain link indices
        self.centroid = np.array([pts[m].mean(axis=0) for m in members])
        self.index = {(int(i), int(j)): k for k, (i, j) in enumerate(e.tolist())}
        self.build_seconds = time.perf_counter() - t0
        self._next_hops = None

    def next_hops(self) -> np.ndarray:
        """(N, S): each robot's next hop towards each robot of its domain (built once;
        :func:`fmnbench.routing.batch_forwarding.next_hop_table`)."""
        if self._next_hops is None:
            from .batch_forwarding import next_hop_table

            self._next_hops = next_hop_table(self)
        return self._next_hops

    def __len__(self) -> int:
        return len(self.tables)

    # ---- state per robot -------------------------------------------------------------------
    def routing_entries(self) -> np.ndarray:
        """(N,) entries each robot holds: |its domain| - 1 robots plus K - 1 domains."""
        sizes = np.array([t.ids.size for t in self.tables])
        return sizes[self.label] - 1 + len(self.tables) - 1

    def protected(self) -> np.ndarray:
        """(K,) whether each domain has an R3 plan (so survives any <= F failures in it)."""
        return np.array([t.plan is not None for t in self.tables], bool)

    def protection_entries(self) -> np.ndarray:
        """(N,) R3 split ratios each robot holds: the (protected arc, own out-arc) pairs with
        protection flow > 0 in its domain's plan."""
        out = np.zeros(self.graph.n_nodes, np.int64)
        for t in self.tables:
            if t.plan is None:
                continue
            e = t.graph.edges
            tail = np.empty(2 * len(e), np.int64)
            tail[0::2], tail[1::2] = e[:, 0], e[:, 1]
            used = (t.plan.protection > _SUPPORT).sum(axis=0)  # per arc a: rows using it
            out[t.ids] += np.bincount(tail, weights=used, minlength=t.ids.size).astype(np.int64)
        return out

    def link_indices(self, failed) -> np.ndarray:
        """Indices into ``graph.edges`` of the links ``failed`` (pairs, either order)."""
        out = []
        for pair in failed:
            i, j = (int(v) for v in pair)
            k = self.index.get((min(i, j), max(i, j)))
            if k is None:
                raise ValueError(f"({i}, {j}) is not a link of the routed graph")
            out.append(k)
        return np.unique(np.array(out, np.int64))

    def state(self, failed=(), incremental: bool = True) -> WideAreaState:
        """Reconfigure after the links ``failed`` (pairs of robot ids) went down; border exits
        updated from the no-failure state (``incremental``,
        :mod:`fmnbench.routing.border_update`) or rebuilt from scratch (the same tables)."""
        return WideAreaState(self, self.link_indices(failed), incremental)


class WideAreaState:
    """The routing after a set of link failures: R3's detours per domain, exit distances and
    next domains; ``local_seconds`` (K,) the time each domain spent reconfiguring,
    ``domain_seconds`` the time H's tables took when some domain pair lost every link."""

    def __init__(self, wa: WideArea, failed: np.ndarray, incremental: bool = True):
        self.wa = wa
        self.failed = set(failed.tolist())
        e = wa.graph.edges
        K = len(wa)
        self.local_seconds = np.zeros(K)
        self._detours = [dict() for _ in range(K)]
        self._failed_local = [set() for _ in range(K)]
        for k in failed.tolist():
            a, b = wa.label[e[k, 0]], wa.label[e[k, 1]]
            if a == b:
                t = wa.tables[a]
                self._failed_local[a].add(_local_link(t, wa.local[e[k, 0]], wa.local[e[k, 1]]))
        for a in range(K):
            if self._failed_local[a]:
                t0 = time.perf_counter()
                self._detours[a] = _snapshots(wa.tables[a].plan, sorted(self._failed_local[a]))
                self.local_seconds[a] += time.perf_counter() - t0
        self._paths = {}
        cross = [k for k in wa.cross.tolist() if k not in self.failed]
        self.border = None
        if wa.domain_metric == "border":
            if incremental:  # only the domains whose exits can change update (timed)
                from .border_update import border_base

                self.border = border_base(wa).tables(failed)
            else:
                from .border_tables import border_tables

                hit = np.zeros(K, bool)
                if any(wa.label[e[k, 0]] != wa.label[e[k, 1]] for k in failed.tolist()):
                    hit[:] = True  # rebuilt: every domain's exit table
                self.border = border_tables(wa, np.array(cross, np.int64), hit)
            self.local_seconds += self.border.local_seconds
            self.domain_seconds = self.border.border_seconds
            return
        # exits: live cross links grouped by (domain, neighbour domain)
        links = {}
        for k in cross:
            i, j = int(e[k, 0]), int(e[k, 1])
            for u, v in ((i, j), (j, i)):
                links.setdefault((int(wa.label[u]), int(wa.label[v])), []).append((u, v))
        # Only the domain pairs that lost a link reconfigure; the others' exits are as before
        # (computed here too, untimed, since a state is built from scratch).
        hit = set()
        for k in failed.tolist():
            a, b = int(wa.label[e[k, 0]]), int(wa.label[e[k, 1]])
            if a != b:
                hit.update({(a, b), (b, a)})
        self.exit_hops, self.exit_link = {}, {}
        for (a, nb), uv in links.items():
            t0 = time.perf_counter()
            pts = wa.graph.points
            best = {}  # each exit robot's shortest live link into nb
            for _, (u, v) in sorted((float(np.hypot(*(pts[u] - pts[v]))), (u, v))
                                    for u, v in uv):
                best.setdefault(u, v)
            xs = np.array(sorted(best), np.int64)
            self.exit_hops[a, nb] = wa.tables[a].hops[:, wa.local[xs]].min(axis=1)
            self.exit_link[a, nb] = best
            if (a, nb) in hit:
                self.local_seconds[a] += time.perf_counter() - t0
        t0 = time.perf_counter()
        self.next_domain = _next_domains(K, links, wa.centroid, wa.domain_metric)
        self.domain_seconds = time.perf_counter() - t0

    def route(self, s: int, t: int) -> tuple[list | None, int]:
        """The route of a packet from robot ``s`` to ``t``: (robots on it, loops cut; its walk's
        hop count), or (None, hops walked) when it is lost."""
        wa = self.wa
        walk, u = [int(s)], int(s)
        T = int(wa.label[t])
        limit = 4 * wa.graph.n_nodes + 16
        while u != t:
            k = wa.index.get((min(u, t), max(u, t))) if wa.direct else None
            if k is not None and k not in self.failed:
                walk.append(int(t))  # t is a live neighbour: deliver
                break
            a = int(wa.label[u])
            tab = wa.tables[a]
            lu = int(wa.local[u])
            if a == T:
                dist = tab.hops[:, wa.local[t]]
            elif self.border is not None:
                c = int(self.border.choice[a][lu, T])
                if c < 0:
                    return None, len(walk) - 1
                x, y = (int(v) for v in self.border.exits[a][c])
                if u == x:
                    u = y
                    walk.append(u)
                    continue
                dist = tab.hops[:, wa.local[x]]
            else:
                nb = int(self.next_domain[a, T])
                if nb < 0:
                    return None, len(walk) - 1
                if u in self.exit_link[a, nb]:
                    u = self.exit_link[a, nb][u]
                    walk.append(u)
                    continue
                dist = self.exit_hops[a, nb]
            if not np.isfinite(dist[lu]):
                return None, len(walk) - 1
            nxt = [int(w) for w in tab.nbrs[lu] if dist[w] == dist[lu] - 1]
            seg = self._segment(a, lu, nxt[0])
            if seg is None:
                return None, len(walk) - 1
            walk += [int(tab.ids[v]) for v in seg]
            u = walk[-1]
            if len(walk) > limit:
                raise RuntimeError(f"route {s} -> {t} did not end in {limit} hops")
        return cut_loops(walk), len(walk) - 1

    def routes(self, pairs) -> list:
        """``[route(s, t) for s, t in pairs]``, every packet a hop at a time in NumPy
        (:func:`fmnbench.routing.batch_forwarding.batch_routes`)."""
        from .batch_forwarding import batch_routes

        return batch_routes(self, pairs)

    def _segment(self, a: int, u: int, w: int) -> list | None:
        """Local robots after ``u`` up to ``w`` when the packet crosses arc u→w of domain a:
        [w] when the link is up, else its R3 detour (expanded over later failures)."""
        tab = self.wa.tables[a]
        k = _local_link(tab, u, w)
        if k not in self._failed_local[a]:
            return [w]
        arc = 2 * k if u < w else 2 * k + 1
        key = (a, arc)
        if key not in self._paths:
            self._paths[key] = _support_path(tab.graph, self._detours[a].get(arc), u, w, k)
        path = self._paths[key]
        if path is None:
            return None
        out = []
        for x, y in zip(path[:-1], path[1:]):
            seg = self._segment(a, x, y)
            if seg is None:
                return None
            out += seg
        return out


def _local_link(tab: DomainTables, u: int, w: int) -> int:
    e = tab.graph.edges
    lo, hi = min(int(u), int(w)), max(int(u), int(w))
    k = int(np.searchsorted(e[:, 0] * tab.ids.size + e[:, 1], lo * tab.ids.size + hi))
    if k >= len(e) or e[k, 0] != lo or e[k, 1] != hi:
        raise ValueError(f"({u}, {w}) is not a link of the domain")
    return k


def _snapshots(plan: R3Plan | None, links: list) -> dict:
    """ξ_e of every arc e of the failed local ``links`` at the moment it fails (R3's rule over
    the protection flows, in link order), normalised to a unit flow; None where no detour is
    left (more failures than the plan protects, or no plan)."""
    if plan is None:
        return {a: None for k in links for a in (2 * k, 2 * k + 1)}
    P = plan.protection.copy()
    out = {}
    for k in links:
        for e in (2 * k, 2 * k + 1):
            row = P[e].copy()
            stay = 1.0 - row[e]
            row[e] = 0.0
            out[e] = row / stay if stay > _DEAD else None
            _reroute(P, e, e, 0)
            P[e] = 0.0
    return out


def _support_path(graph: Graph, xi, u: int, w: int, link: int) -> list | None:
    """Fewest-hop path u → w over the arcs with ξ > 0 (not on ``link``), or None."""
    if xi is None:
        return None
    e = graph.edges
    arcs = np.flatnonzero(xi > _SUPPORT)
    arcs = arcs[arcs // 2 != link]
    tail = np.where(arcs % 2 == 0, e[arcs // 2, 0], e[arcs // 2, 1])
    head = np.where(arcs % 2 == 0, e[arcs // 2, 1], e[arcs // 2, 0])
    out = {}
    for x, y in zip(tail.tolist(), head.tolist()):
        out.setdefault(x, []).append(y)
    prev, frontier = {u: None}, [u]
    while frontier and w not in prev:
        nxt = []
        for x in frontier:
            for y in sorted(out.get(x, ())):
                if y not in prev:
                    prev[y] = x
                    nxt.append(y)
        frontier = nxt
    if w not in prev:
        return None
    path = [w]
    while prev[path[-1]] is not None:
        path.append(prev[path[-1]])
    return path[::-1]


def _next_domains(K: int, links: dict, centroid: np.ndarray,
                  metric: str = "hops") -> np.ndarray:
    """(K, K): the next domain from A towards T on H's shortest path (``metric``: ``hops``,
    every domain pair 1, or ``centroid``, the distance between the domains' centroids; -1 when
    T cannot be reached, A itself on the diagonal)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import shortest_path

    pairs = np.array(sorted({(a, b) for a, b in links if a < b}), np.int64).reshape(-1, 2)
    if len(pairs) == 0:
        nd = np.full((K, K), -1, np.int64)
        np.fill_diagonal(nd, np.arange(K))
        return nd
    if metric == "hops":
        w = np.ones(len(pairs))
    else:
        w = np.maximum(np.hypot(*(centroid[pairs[:, 0]] - centroid[pairs[:, 1]]).T), 1e-12)
    H = sp.coo_matrix((w, (pairs[:, 0], pairs[:, 1])), shape=(K, K)).tocsr()
    _, pred = shortest_path(H, directed=False, return_predecessors=True)
    nd = pred.T.astype(np.int64)  # pred[T, A]: A's neighbour towards T in T's tree
    nd[nd < 0] = -1
    np.fill_diagonal(nd, np.arange(K))
    return nd


def wide_area(graph: Graph, domains: Domains | None = None, F: int = 1, capacity=1.0,
              load: float = 0.2, *, size: int = 50, augment_links: bool = True,
              protect: bool = True, max_variables: int | None = None,
              domain_metric: str = "border", direct: bool = True) -> WideArea:
    """Hierarchical routing of ``graph`` over ``domains`` (default
    ``fb.local_domains(graph, size)``; or (N,) domain labels), protected by R3 against ``F``
    link failures per domain (``capacity`` per link, each domain's plan for a uniform demand
    of ``load``). With ``augment_links`` the domains and the domain pairs short of F+1 links
    are augmented (``added_intra``, ``added_inter``, ``energy_*``, ``short_pairs``). A domain
    whose LP exceeds ``max_variables`` (default: ``fb.r3``'s) gets no plan (``refused``).
    ``domain_metric`` picks the exits: ``border`` (default: fewest robot hops to the next
    domain over the border graph, :mod:`fmnbench.routing.border_tables`), or the next domain
    on the domain graph's fewest domain ``hops`` or ``centroid`` distance, then the nearest
    exit into it. With ``direct`` a robot delivers straight to a target it has a live link to
    (its own links, which it knows anyway; not counted in ``routing_entries``)."""
    from .domains import local_domains

    if not isinstance(graph, Graph):
        raise ValueError(f"graph must be a fmnbench Graph; got {type(graph).__name__}")
    if isinstance(F, bool) or not isinstance(F, (int, np.integer)) or F < 1:
        raise ValueError(f"F must be an integer >= 1; got {F!r}")
    if domains is None:
        domains = local_domains(graph, size)
    return WideArea(graph, domains, int(F), capacity, load, augment_links, protect,
                    max_variables, domain_metric, direct)
