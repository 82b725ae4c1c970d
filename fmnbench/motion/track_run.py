"""Networks on recorded motion (``fmnbench track``): every chosen family built on each frame's
agents, links followed by agent id.

Each processed frame (:mod:`fmnbench.motion.trajectories`) gives the present agents, sorted by
id; each family's graph is built on them. A link is the pair of its endpoints' agent ids
(as int64 keys of dense agent numbers, :class:`AgentIndex`), so between two processed frames

* ``survival`` = kept / (previous links whose both endpoints are present now),
* ``jaccard`` = kept / (union of both frames' links among the agents present in both),

and agents entering or leaving change neither. Lifetimes (Kaplan-Meier,
:mod:`fmnbench.motion.linkstats`) count processed frames; a link ended by an endpoint leaving
is censored, not a death.

Families (:data:`FAMILIES`): ``fmn`` (the paper's rules with bridges), its variants
``fmn-paper`` (rules 1-3 only), ``fmn-star`` / ``fmn-mst`` / ``fmn-gabriel`` (clique rule),
``fmn-edge`` / ``fmn-colleague`` (adjacency reading); ``gabriel``, ``delaunay``; with a range
R: ``rgg`` (radius R) and the restrictions ``rfmn``, ``rd``, ``rg`` (links longer than R
dropped); and ``fmn(h=H)``, the stable FMN (:func:`fmnbench.fmn` with ``previous=`` the last
frame's stable FMN, mapped to this frame's agents by id: a leaving agent's links and clique
are dropped, an entering one starts in its own leaf; when the agents are the same the previous
tree is followed, else the stable tree is grown from the previous one mapped likewise, without
the incremental rebuild).

Per frame and family: agents, edges, kept, survival, jaccard, range_violation (share of
links longer than R; NaN without a range), components (1 for an FMN with bridges, connected by
its rule 4; else counted), efficiency (hop, exact), eff_per_edge and build_s (the family's
build time). :func:`run_track` also returns each frame's seconds (``frame_s``: every family
and metric), so a warm rate leaves out the first frame's compilation.

A frame's graph-only measures are :mod:`fmnbench.motion.track_frames`'; with ``workers > 1``
the plain families' frames are measured on several cores (:mod:`fmnbench.motion.track_workers`)
and handed back in order, and everything here (ids, survival, lifetimes, the stable FMN) runs
as in the serial run.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Mapping

import numpy as np

from .linkstats import LinkTracker, kaplan_meier, median_of_curve
from .track_frames import STABLE, BuildSpec, build_and_measure, builder

FAMILIES = ("fmn", "fmn-paper", "fmn-star", "fmn-mst", "fmn-gabriel", "fmn-edge",
            "fmn-colleague", "gabriel", "delaunay", "rgg", "rfmn", "rd", "rg")
RANGE_FAMILIES = ("rgg", "rfmn", "rd", "rg")
FIELDS = ("frame", "family", "agents", "edges", "kept", "survival", "jaccard",
          "range_violation", "components", "efficiency", "eff_per_edge", "build_s")
#: Agent ids become dense numbers below this; a link's key is ``a * KEY_BASE + b``.
KEY_BASE = np.int64(2**31)


def stable_name(h: float) -> str:
    return f"fmn(h={h:g})"


def check_families(names, range_r=None, stable=None) -> tuple[str, ...]:
    """The families to run, in order, each known; the stable FMN appended for ``stable``."""
    from ..graphs.fmn_rules import check_hysteresis

    out = []
    for name in names:
        name = name.strip().lower()
        if not name:
            continue
        if name not in FAMILIES and not STABLE.match(name):
            raise ValueError(f"--families: unknown family {name!r}; choose from "
                             f"{', '.join(FAMILIES)} (and --stable H for the stable FMN)")
        m = STABLE.match(name)
        if m:
            name = stable_name(check_hysteresis(m.group(1), "the stable FMN's h"))
        if name in RANGE_FAMILIES and range_r is None:
            raise ValueError(f"--families {name} needs --range R")
        if name not in out:
            out.append(name)
    if stable is not None:
        h = check_hysteresis(stable, "--stable")
        if h == 0:
            raise ValueError("--stable must be > 0 (0 would be the plain fmn family)")
        if stable_name(h) not in out:
            out.append(stable_name(h))
    if not out:
        raise ValueError("--families: give at least one family")
    return tuple(out)


class AgentIndex:
    """Dense numbers 0, 1, 2, ... of the agent ids in order of first appearance."""

    def __init__(self):
        self._ids = np.zeros(0, np.int64)  # sorted
        self._num = np.zeros(0, np.int64)

    def __len__(self) -> int:
        return len(self._num)

    def __call__(self, ids: np.ndarray) -> np.ndarray:
        pos = np.searchsorted(self._ids, ids)
        known = np.zeros(len(ids), bool)
        inside = pos < len(self._ids)
        known[inside] = self._ids[pos[inside]] == ids[inside]
        if not known.all():
            new = ids[~known]
            self._ids = np.concatenate([self._ids, new])
            self._num = np.concatenate([self._num, np.arange(len(new)) + len(self._num)])
            o = np.argsort(self._ids, kind="stable")
            self._ids, self._num = self._ids[o], self._num[o]
            pos = np.searchsorted(self._ids, ids)
        if len(self._num) >= KEY_BASE:  # pragma: no cover (2**31 agents)
            raise ValueError("more than 2**31 distinct agents")
        return self._num[pos]


def link_keys(edges: np.ndarray, dense: np.ndarray) -> np.ndarray:
    """Sorted unique keys of the links (rows of vertex numbers) by the agents' dense ids."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    a, b = dense[e[:, 0]], dense[e[:, 1]]
    keys = np.minimum(a, b) * KEY_BASE + np.maximum(a, b)
    if len(keys) > 1 and (keys[1:] > keys[:-1]).all():  # canonical edges, dense ids in order
        return keys
    return np.unique(keys)


def _endpoints_in(keys: np.ndarray, present: np.ndarray) -> np.ndarray:
    """Mask of the links whose both endpoints are in the sorted dense id array ``present``."""
    a, b = keys // KEY_BASE, keys % KEY_BASE

    def isin(v):
        pos = np.minimum(np.searchsorted(present, v), max(len(present) - 1, 0))
        return present[pos] == v if len(present) else np.zeros(len(v), bool)

    return isin(a) & isin(b)


def map_previous(graph, old_ids: np.ndarray, new_ids: np.ndarray, x: np.ndarray):
    """The stable FMN ``graph`` of the agents ``old_ids`` as the previous graph of the agents
    ``new_ids`` at positions ``x`` (module docstring): ``(graph, same agents?)``."""
    from ..core.graph import Graph
    from ..graphs.fmn_follow import clique_state
    from ..graphs.fmn_rules import membership_of

    if len(old_ids) == len(new_ids) and np.array_equal(old_ids, new_ids):
        return graph, True
    pos = np.searchsorted(new_ids, old_ids)
    pos = np.minimum(pos, len(new_ids) - 1)
    stays = new_ids[pos] == old_ids  # old vertex -> is it present now
    new_of_old = np.where(stays, pos, -1)
    e = np.asarray(graph.edges, dtype=np.int64)
    keep = stays[e[:, 0]] & stays[e[:, 1]] if len(e) else np.zeros(0, bool)
    edges = np.sort(new_of_old[e[keep]], axis=1) if keep.any() else np.zeros((0, 2), np.int64)
    kinds = np.asarray(graph.kinds)[keep] if graph.kinds is not None else None
    membership = np.full(len(new_ids), -1, np.int64)
    membership[new_of_old[stays]] = membership_of(graph)[stays]
    # following cliques: a leaving agent drops out of its clique, an entering one is free
    old_clique, clique_box, _ = clique_state(graph)
    clique_of = np.full(len(new_ids), -1, np.int64)
    clique_of[new_of_old[stays]] = old_clique[stays]
    # the previous tree with the present agents' previous positions (new agents: where they
    # are now), so the tracked root moves by the mean displacement of those who stayed
    tree = graph.meta["tree"]
    prev_x = x.copy()
    prev_x[new_of_old[stays]] = np.asarray(tree.vertices)[stays]
    tree = dataclasses.replace(tree, vertices=prev_x)
    meta = {"membership": membership, "tree": tree, "clique_of": clique_of,
            "clique_box": clique_box}
    return Graph(x, edges, kinds, graph.name, meta), False


def run_track(frames, families, range_r=None, eps: float = 0.5e-3, leaf_size=None,
              extra=None, on_frame=None, on_row=None, workers: int = 1,
              chunk_frames: int | None = None, on_workers=None, **worker_options) -> dict:
    """Run ``families`` over the :class:`fmnbench.motion.trajectories.Frame` iterable
    ``frames``; returns per-frame rows (:data:`FIELDS`; None when ``on_row`` takes each row
    instead, so a long file's rows need not stay in memory) and each family's lifetimes and
    Kaplan-Meier curve. ``on_frame(index, frame, graphs)`` is called after each frame with
    the family -> Graph dict (progress, animation frames).

    ``workers > 1``: the plain families' graphs are built and measured on ``workers`` cores
    (:func:`fmnbench.motion.track_workers.measured_frames`, chunks of ``chunk_frames``;
    ``on_workers(n)`` when its ``n`` worker processes start; ``worker_options`` go to it),
    the rest here in frame order:
    the same rows and lifetimes as ``workers=1`` but for the build times. If Taichi has not
    started yet and no thread count was chosen, this process then runs one Taichi thread."""
    spec = BuildSpec(range_r, eps, leaf_size, extra)
    build = {f: builder(f, spec) for f in families}
    plain = tuple(f for f in families if not STABLE.match(f))
    if workers > 1 and plain and os.name == "posix":  # (workers: POSIX file passing)
        from ..core import runtime
        from .track_workers import CHUNK_FRAMES, measured_frames

        if not runtime.settings()["initialised"] and runtime.thread_setting() is None:
            runtime.configure(threads=1)  # a core per process
        source = measured_frames(frames, plain, spec, workers, chunk_frames or CHUNK_FRAMES,
                                 on_start=on_workers, **worker_options)
    else:
        source = ((fr, None) for fr in frames)
    index = AgentIndex()
    trackers = {f: LinkTracker() for f in families}
    prev = dict.fromkeys(families)  # (graph, ids) of the last frame (stable families)
    prev_keys = dict.fromkeys(families)
    prev_present = None
    rows = []
    n_frames = 0
    frame_s = []
    nan = float("nan")
    t_frame = time.perf_counter()
    with contextlib.closing(source):  # workers end with the run, also on an error
        for k, (fr, done) in enumerate(source):
            dense = index(fr.ids)
            present = np.sort(dense)
            same_agents = prev_present is not None and np.array_equal(present, prev_present)
            graphs = {}
            for f in families:
                if done is not None and f in done:
                    m = done[f]
                else:
                    p = prev[f]
                    arg = (map_previous(p[0], p[1], fr.ids, fr.xy)
                           if p is not None and STABLE.match(f) else None)
                    m = build_and_measure(build[f], fr.xy, arg, range_r)
                keys = link_keys(m.edges, dense)
                row = dict(frame=fr.frame, family=f, agents=len(fr.ids), edges=len(keys))
                if prev_keys[f] is None:
                    trackers[f].update(keys)
                    row.update(kept=nan, survival=nan, jaccard=nan)
                else:
                    old = prev_keys[f]
                    if same_agents:  # every link's endpoints are present in both frames
                        n_old, n_new, gone = len(old), len(keys), None
                    else:
                        shared = _endpoints_in(old, present)
                        n_old = int(np.count_nonzero(shared))
                        n_new = int(np.count_nonzero(_endpoints_in(keys, prev_present)))
                        gone = old[~shared]  # (sorted) links that lost an endpoint: censored
                    # a link in both frames has its endpoints present in both: the links kept
                    # are all those the tracker finds again
                    kept = trackers[f].update(keys, censored=gone)
                    union = n_old + n_new - kept
                    row.update(kept=kept, survival=kept / n_old if n_old else nan,
                               jaccard=kept / union if union else nan)
                row.update(range_violation=m.range_violation, components=m.components,
                           efficiency=m.efficiency,
                           eff_per_edge=m.efficiency / len(keys) if len(keys) else 0.0,
                           build_s=m.build_s)
                if on_row is None:
                    rows.append(row)
                else:
                    on_row(row)
                prev_keys[f] = keys
                if f not in plain:
                    prev[f] = (m.graph, fr.ids)
                graphs[f] = m
            prev_present = present
            n_frames += 1
            if on_frame is not None:
                on_frame(k, fr, FrameGraphs(fr, graphs))
            now = time.perf_counter()  # reading the frame, every family and metric, the callback
            frame_s.append(now - t_frame)
            t_frame = now
    if n_frames == 0:
        raise ValueError("no frame to process: every frame was outside --frames, skipped by "
                         "--every or held fewer than 2 agents")
    out = {"rows": rows if on_row is None else None, "frames": n_frames,
           "agents_seen": len(index), "lifetimes": {}, "frame_s": np.array(frame_s)}
    for f in families:
        d, obs = trackers[f].lifetimes()
        t, s = kaplan_meier(d, obs)
        out["lifetimes"][f] = dict(durations=d, observed=obs, km_t=t, km_s=s,
                                   median=median_of_curve(t, s))
    return out


class FrameGraphs(Mapping):
    """A frame's family -> Graph (what ``on_frame`` gets); a graph measured in a worker
    process (its edges only) is made on first access."""

    def __init__(self, fr, measured: dict):
        self._fr, self._m = fr, measured

    def __getitem__(self, family):
        m = self._m[family]
        if m.graph is None:
            from ..core.graph import Graph

            m.graph = Graph(self._fr.xy, m.edges, None, family, {})
        return m.graph

    def __iter__(self):
        return iter(self._m)

    def __len__(self) -> int:
        return len(self._m)


def summarize(columns: dict, lifetimes: dict, families) -> dict:
    """Per family (``columns``: ``{family: {field: per-frame array}}``): survival_mean,
    jaccard_mean (means over transitions), median_lifetime_frames (Kaplan-Meier, censored;
    None when more than half the links outlive the data), range_violation_mean, edges_mean,
    eff_per_edge_mean, build_s_median."""
    out = {}
    for f in families:
        col = columns[f]

        def mean(q, col=col):
            v = np.asarray(col[q], dtype=np.float64)
            v = v[np.isfinite(v)]
            return float(v.mean()) if v.size else None

        med = lifetimes[f]["median"]
        out[f] = dict(survival_mean=mean("survival"), jaccard_mean=mean("jaccard"),
                      median_lifetime_frames=med if np.isfinite(med) else None,
                      range_violation_mean=mean("range_violation"), edges_mean=mean("edges"),
                      eff_per_edge_mean=mean("eff_per_edge"),
                      build_s_median=float(np.median(col["build_s"])))
    return out
