"""Networks in motion: how each family's links live while the robots move (Figure 7).

One simulation (:class:`fmnbench.motion.Simulation`) moves the robots; at every step each
tracked family is built on the current positions and on the positions extrapolated one step
ahead (``x + dt v``: what a network built now could anticipate), and per step we record

* ``edges``, ``survival`` (the share of the previous step's links still present) and
  ``jaccard`` (against the previous step);
* ``range_violation``: the share of links longer than the radio range ``range_r``;
* ``predictability``: Jaccard of the graph on the extrapolated positions with the graph
  actually built at the next step;
* ``eff_per_edge``: hop efficiency per edge (the price of stability);
* ``build_s``: the family's build time (FMN variants: from the FMM's tree, which the motion
  needs anyway; Gabriel and Delaunay: from the points).

Link lifetimes go through :class:`fmnbench.motion.linkstats.LinkTracker` (Kaplan-Meier curves with
censoring). Families: ``FMN`` (the paper's, rebuilt from the FMM's tree), ``FMN(h=…)`` (the
stable FMN with hysteresis h: ``fmn(previous=..., hysteresis=h)``), ``G`` (Gabriel), ``D``
(Delaunay).
"""

from __future__ import annotations

import re
import time

import numpy as np

from .linkstats import LinkTracker, churn, edge_keys, jaccard, kaplan_meier, median_lifetime
from .scenario import Scenario
from .simulation import MotionParams, Simulation

PER_STEP = ("edges", "survival", "jaccard", "range_violation", "predictability",
            "eff_per_edge", "build_s")
_STABLE = re.compile(r"^FMN\(h=([0-9.]+)\)$")


#: Topology-control families that can move (no radio range needed): label -> family name of
#: ``graphs.topology_families.build_topology`` (k = 6 cones / neighbours, β = 1.5).
MOVING_TOPOLOGY = {"EMST": "emst", "RNG": "rng", "BETA1.5": "beta", "XTC": "xtc",
                   "YAO6": "yao", "THETA6": "theta", "KNN6": "knn", "MKNN6": "mknn"}


def family_names(hystereses=(), topology=()) -> tuple[str, ...]:
    """The FMN, its stable variants, Gabriel, Delaunay, then the ``topology`` labels (keys of
    :data:`MOVING_TOPOLOGY`)."""
    for t in topology:
        if t not in MOVING_TOPOLOGY:
            raise ValueError(f"unknown moving topology family {t!r}; choose from "
                             f"{', '.join(MOVING_TOPOLOGY)}")
    return ("FMN", *(f"FMN(h={h:g})" for h in hystereses), "G", "D", *topology)


def _builder(name: str, scenario: Scenario, params: MotionParams):
    """``build(points, tree, previous) -> Graph`` of a family (``tree``: the FMM's tree of
    ``points``, or None to build one)."""
    from ..graphs.fmn_rules import fmn
    from ..graphs.proximity import delaunay, gabriel
    from ..tree.build import quadtree

    def tree_of(points, tree):
        if tree is not None:
            return tree
        return quadtree(points, eps=params.eps, leaf_size=params.leaf_size or None,
                        extra_points=scenario.charges_xy)

    if name == "FMN":
        return lambda pts, tree, prev: fmn(pts, tree=tree_of(pts, tree))
    m = _STABLE.match(name)
    if m:
        h = float(m.group(1))

        def stable(pts, tree, prev):
            if prev is None:  # the first step: the FMM's tree, the plain FMN
                return fmn(pts, tree=tree_of(pts, tree))
            # later steps: the stable tree (tracked root, split hysteresis) grown from the
            # previous step's, not the FMM's FMMLIB2D tree
            return fmn(pts, previous=prev, hysteresis=h, eps=params.eps,
                       leaf_size=params.leaf_size or None, extra_points=scenario.charges_xy)
        return stable
    if name == "G":
        return lambda pts, tree, prev: gabriel(pts)
    if name == "D":
        return lambda pts, tree, prev: delaunay(pts)
    if name in MOVING_TOPOLOGY:
        from ..graphs.topology_families import build_topology

        return lambda pts, tree, prev: build_topology(MOVING_TOPOLOGY[name], pts)
    raise ValueError(f"unknown family {name!r}; choose FMN, FMN(h=...), G, D or one of "
                     f"{', '.join(MOVING_TOPOLOGY)}")


def track(scenario: Scenario, robots, params: MotionParams, steps: int, families,
          range_r: float) -> dict:
    """Run ``steps`` steps and return the per-step arrays ``<quantity>_<family>`` (steps + 1
    values; survival/jaccard NaN at step 0, predictability NaN at the last step), each
    family's lifetimes (``lifetime_<family>``, ``observed_<family>``) and Kaplan-Meier curve
    (``km_t_<family>``, ``km_s_<family>``)."""
    from ..metrics import path_efficiency as metrics

    sim = Simulation(scenario, robots, params)
    n = sim.n
    build = {f: _builder(f, scenario, params) for f in families}
    out = {f"{q}_{f}": np.full(steps + 1, np.nan) for f in families for q in PER_STEP}
    trackers = {f: LinkTracker() for f in families}
    prev_graph = dict.fromkeys(families)
    prev_keys = dict.fromkeys(families)
    predicted = dict.fromkeys(families)
    for k in range(steps + 1):
        res = sim.evaluate()
        x, tree = res.positions, res.graph.meta["tree"]
        ahead = x + params.dt * sim.v
        for f in families:
            t0 = time.perf_counter()
            g = res.graph if f == "FMN" else build[f](x, tree, prev_graph[f])
            # the FMN was built by evaluate() from the FMM's tree: its own time
            out[f"build_s_{f}"][k] = (res.timings["fmn"] if f == "FMN"
                                      else time.perf_counter() - t0)
            keys = edge_keys(g.edges, n)
            ch = churn(prev_keys[f], keys)
            lengths = g.lengths()
            out[f"edges_{f}"][k] = len(keys)
            out[f"survival_{f}"][k] = ch["survival"]
            out[f"jaccard_{f}"][k] = ch["jaccard"]
            out[f"range_violation_{f}"][k] = float(np.mean(lengths > range_r)) if len(
                lengths) else 0.0
            out[f"eff_per_edge_{f}"][k] = (metrics.efficiency(g, "hop") / len(keys)
                                           if len(keys) else 0.0)
            if predicted[f] is not None:
                out[f"predictability_{f}"][k - 1] = jaccard(predicted[f], keys)
            if k < steps:
                predicted[f] = edge_keys(build[f](ahead, None, g).edges, n)
            trackers[f].update(keys)
            prev_graph[f], prev_keys[f] = g, keys
        if k < steps:
            sim.advance(res.force)
    for f in families:
        d, obs = trackers[f].lifetimes()
        out[f"lifetime_{f}"], out[f"observed_{f}"] = d, obs
        out[f"km_t_{f}"], out[f"km_s_{f}"] = kaplan_meier(d, obs)
        out[f"median_lifetime_{f}"] = np.float64(median_lifetime(d, obs))
    return out
