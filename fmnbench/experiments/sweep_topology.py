"""Topology-control families in the fig5/fig6 sweep (``[sweep] topology = [...]``).

The sweep config names families by their command-line names
(:data:`fmnbench.graphs.topology_families.TOPOLOGY`: ``"lmst"``, ``"xtc"``, ``"yao"``, ...); the
saved arrays use their labels (``edges_LMST``, ``eff_hop_XTC``, ``degree_YAO6``, ...; k = 6
cones / neighbours, β = 1.5). As the paper restricts D and G to the range, the families whose
definition only looks at shorter links (EMST, RNG, β-skeleton, XTC: their witnesses lie within
the link's length, so the family under range r *is* the unlimited family restricted to r) are
built once and restricted by the sweep's prefix rule (:data:`RESTRICTED`); the others (LMST,
Yao, Θ, CBTC, k-NN) are defined by the range and are built at every r of the grid
(:func:`per_r_rows`), their metrics computed once per distinct graph.
"""

from __future__ import annotations

import numpy as np

from ..core.trialdata import PER_R

#: Families built once and restricted to each r (the sweep's prefix rule applies).
RESTRICTED = ("emst", "rng", "beta", "xtc")


def labels(names) -> tuple[str, ...]:
    """The saved-array labels of the command-line ``names`` (checked, no repeats)."""
    from ..graphs.topology_families import TOPOLOGY, topology_label

    out = []
    for n in names:
        if n not in TOPOLOGY:
            raise ValueError(f"unknown topology family {n!r} in sweep.topology; choose from "
                             f"{', '.join(TOPOLOGY)}")
        if topology_label(n) in out:
            raise ValueError(f"sweep.topology names {n!r} twice")
        out.append(topology_label(n))
    return tuple(out)


def restricted_edges(pts: np.ndarray, names) -> dict:
    """``{label: edges}`` of the :data:`RESTRICTED` families among ``names``, unlimited range."""
    from ..graphs.topology_families import build_topology, topology_label

    return {topology_label(n): build_topology(n, pts).edges for n in names if n in RESTRICTED}


def per_r_rows(pts: np.ndarray, names, rs: np.ndarray, thr: float, r_top: float, sources,
               graph_metrics) -> dict:
    """The saved rows of the families among ``names`` that are built at each r: for each,
    ``<quantity>_<label>`` over ``rs`` (:data:`PER_R`), ``longest_``/``total_edges_`` at
    ``r_top``, ``n_distinct_`` (distinct graphs over the grid) and ``degree_`` at the trial's
    threshold ``thr``. ``graph_metrics(pts, edges, sources)``: the sweep's metrics of one graph."""
    from ..graphs.topology_families import build_topology, topology_label

    out = {}
    for n in names:
        if n in RESTRICTED:
            continue
        name = topology_label(n)
        cache = {}  # edge bytes -> metrics: the grid's radii often give one graph
        rows = {key: np.zeros(len(rs)) for key in PER_R}
        for i, r in enumerate(rs):
            e = build_topology(n, pts, float(r)).edges
            k = e.tobytes()
            if k not in cache:
                cache[k] = graph_metrics(pts, e, sources)
            for key in PER_R:
                rows[key][i] = cache[k][key]
        top = build_topology(n, pts, r_top)
        lengths = top.lengths()
        out[f"longest_{name}"] = np.float64(lengths.max() if len(lengths) else 0.0)
        out[f"total_edges_{name}"] = np.int64(top.n_edges)
        out[f"n_distinct_{name}"] = np.int64(len(cache))
        for key in PER_R:
            out[f"{key}_{name}"] = rows[key]
        deg = np.bincount(build_topology(n, pts, thr).edges.ravel(), minlength=len(pts))
        out[f"degree_{name}"] = np.bincount(deg).astype(np.int64)
    return out
