"""A motion run: steps the :class:`fmnbench.motion.Simulation`, records per-step network
metrics (components, efficiency, edge churn, distances, stage times), optionally rebuilds the
Delaunay/Gabriel baseline each step, and streams trajectories to disk.

See :mod:`fmnbench.motion` for the dynamics and the efficiency sampling rule.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.results import atomic_path, save_npz
from .linkstats import churn, churn_counts, edge_keys
from .scenario import Scenario
from .simulation import _SAMPLE_TAG, BASELINES, MotionParams, Simulation, StepResult, check_steps
from .trajectory_writer import TrajectoryWriter

# ---- per-step records --------------------------------------------------------------------------

#: Radio-range columns (``keep`` given to :func:`run_motion`; NaN otherwise): UDG(R) connected,
#: components, robots cut off, lambda_2, RFMN(R) connected, the protected links, robots the
#: guard held back on the step into this configuration, connectivity-keeping seconds, and the
#: robots' mean path length so far.
RANGE_FIELDS = (
    "range", "udg_connected", "udg_components", "udg_cut_off", "lambda2", "rfmn_connected",
    "udg_links", "protected_links", "guard_held", "keep_s", "path_length_mean",
)

#: Columns of the per-step metrics (CSV), in order.
RECORD_FIELDS = (
    "step", "time", "n_robots", "n_edges", "n_components", "components_paper", "n_bridge_edges",
    "efficiency_hop", "efficiency_hop_se", "efficiency_sources",
    "edges_kept", "edges_added", "edges_removed", "edge_jaccard", "edge_survival",
    "edge_mean", "edge_max", "at_goal_fraction", "min_robot_distance", "phi_mean",
    "fmm_s", "tree_s", "fmn_s", "step_s",
    "gabriel_s", "gabriel_edges", "gabriel_kept", "gabriel_jaccard", "gabriel_survival",
    *RANGE_FIELDS,
)


def efficiency_sample(n: int, m: int, seed: int) -> np.ndarray:
    """The run's fixed source sample for the efficiency estimate (module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, _SAMPLE_TAG]))
    return np.sort(rng.choice(n, size=min(m, n), replace=False)).astype(np.int64)


# ---- the run -----------------------------------------------------------------------------------


@dataclass
class MotionRun:
    records: list  # dicts with RECORD_FIELDS
    simulation: Simulation
    last: StepResult  # the final configuration, evaluated
    sample: np.ndarray | None  # efficiency source sample (None: exact)
    totals: dict  # summed stage seconds over all evaluated configurations
    trajectory: Path | None = None
    step_seconds: list = field(default_factory=list)  # FMM + tree + FMN of every configuration
    gabriel_seconds: list = field(default_factory=list)  # Delaunay + Gabriel rebuild, per step


def record_steps(steps: int, record_every: int) -> list[int]:
    """Configurations recorded: 0, record_every, 2 record_every, ... and always ``steps``."""
    out = list(range(0, steps + 1, record_every))
    if out[-1] != steps:
        out.append(steps)
    return out


def animation_steps(recorded: list[int], max_frames: int) -> np.ndarray:
    """At most ``max_frames`` of the recorded steps, evenly spaced, first and last included."""
    if max_frames <= 0 or not recorded:
        return np.zeros(0, dtype=np.int64)
    idx = np.unique(np.linspace(0, len(recorded) - 1, min(max_frames, len(recorded))).round()
                    .astype(int))
    return np.asarray(recorded, dtype=np.int64)[idx]


def run_motion(scenario: Scenario, robots, params: MotionParams | None = None,
               steps: int = 200, record_every: int = 1, seed: int = 0, baseline: str = "none",
               efficiency_exact_max: int = 5000, efficiency_sources: int = 48,
               efficiency_every: int = 16, trajectory_dir=None, progress=None, on_record=None,
               graph_steps=(), keep=None, trajectory_dtype="float32") -> MotionRun:
    """Run ``steps`` steps; evaluate configurations ``x_0 .. x_steps`` (FMM + tree + FMN each);
    record metrics on :func:`record_steps`. ``trajectory_dir``: write frames there
    (:class:`TrajectoryWriter`, streamed into ``trajectories.npz``); the FMNs of the
    configurations in ``graph_steps`` are kept too (``frames.npz``: what an animation draws);
    ``trajectory_dtype`` ("float32" or "float64") is the positions' type.
    The sampled hop efficiency (above ``efficiency_exact_max`` robots) is computed on every
    ``efficiency_every``-th recorded configuration and the last (NaN on the others); the exact
    one on every recorded configuration (defaults as ``configs/motion.toml``).
    ``progress``: a tqdm-like object (``update``, ``set_postfix``). ``on_record(record,
    step_result)``: callback. ``keep``: a :class:`fmnbench.motion.keep_connected.KeepParams`
    (radio range measures of :mod:`fmnbench.motion.connectivity` on every record, and its
    connectivity-keeping method)."""
    from ..metrics import path_efficiency as metrics

    steps = check_steps(steps)
    record_every = check_steps(record_every, "record_every")
    efficiency_every = check_steps(efficiency_every, "efficiency_every")
    if baseline not in BASELINES:
        raise ValueError(f"baseline must be one of {', '.join(BASELINES)}; got {baseline!r}")
    sim = Simulation(scenario, robots, params)
    keeper = range_state = None
    if keep is not None:
        from .keep_connected import Keeper

        keeper = Keeper(keep)
        range_state = {"v": None, "path": np.zeros(sim.n), "held": 0, "solver": {}}
    graph_steps = {int(k) for k in graph_steps}
    frame_graphs = {}
    n = sim.n
    rec_at = set(record_steps(steps, record_every))
    sample = None if n <= efficiency_exact_max else efficiency_sample(n, efficiency_sources, seed)
    writer = (TrajectoryWriter(trajectory_dir, len(rec_at), n, dtype=np.dtype(trajectory_dtype))
              if trajectory_dir is not None else None)
    records = []
    totals = {"fmm": 0.0, "tree": 0.0, "fmn": 0.0, "advance": 0.0, "gabriel": 0.0, "steps": 0}
    prev_edges = prev_gab = None  # the previous configuration's FMN edges (churn)
    last = None
    step_seconds, gabriel_seconds = [], []
    t_start = time.perf_counter()
    try:
        for k in range(steps + 1):
            t0 = time.perf_counter()
            if keeper is not None:
                keeper.prepare(sim, last.graph if last is not None else None)
            res = sim.evaluate()
            if keeper is not None:
                extra = keeper.extra_force(sim.x)
                if extra is not None:
                    res.force = res.force + extra
            gab = None
            if baseline == "gabriel":
                from ..graphs.proximity import gabriel

                tg = time.perf_counter()
                gg = gabriel(res.positions)
                gab_s = time.perf_counter() - tg
                gkeys = edge_keys(gg.edges, n)
                gab = dict(churn(prev_gab, gkeys), s=gab_s, edges=len(gkeys))
                prev_gab = gkeys
                totals["gabriel"] += gab_s
                gabriel_seconds.append(gab_s)
            for s in ("fmm", "tree", "fmn"):
                totals[s] += res.timings[s]
            totals["steps"] += 1
            keep_s = 0.0 if keeper is None else keeper.seconds
            step_seconds.append(res.timings["fmm"] + res.timings["tree"] + res.timings["fmn"]
                                + keep_s)
            if k in rec_at:
                due = k == steps or len(records) % efficiency_every == 0
                rec = _record(k, k * sim.params.dt, res, prev_edges, gab, sim,
                              sample if due or sample is None else False, metrics)
                if keeper is not None:
                    rec.update(_range_record(res, keeper, range_state, keep_s))
                records.append(rec)
                if writer is not None:
                    writer.write(k, res.positions, sim.frozen)
                if on_record is not None:
                    on_record(rec, res)
            if k in graph_steps:
                frame_graphs[k] = (res.graph.edges.astype(np.int32), res.graph.kinds)
            last = res
            prev_edges = res.graph.edges
            if k < steps:
                ta = time.perf_counter()
                x_old, frozen_old = sim.x, sim.frozen.copy()
                sim.advance(res.force)
                if keeper is not None:
                    keeper.seconds = 0.0
                    range_state["held"] = keeper.guard(sim, x_old, frozen_old)
                    d = sim.x - x_old
                    range_state["path"] += np.hypot(d[:, 0], d[:, 1])
                totals["advance"] += time.perf_counter() - ta
            if progress is not None:
                progress.update(1)
                el = time.perf_counter() - t_start
                progress.set_postfix(step_s=f"{time.perf_counter() - t0:.3f}",
                                     at_goal=f"{sim.frozen.mean():.2f}",
                                     rate=f"{(k + 1) / el:.1f}/s", refresh=False)
    finally:
        traj = None
        if writer is not None:
            extra = dict(final_positions=sim.x, final_velocities=sim.v, final_frozen=sim.frozen,
                         charges_xy=sim.scenario.charges_xy, charges_q=sim.scenario.charges_q,
                         is_goal=sim.scenario.is_goal, dt=np.float64(sim.params.dt))
            traj = writer.close(Path(trajectory_dir) / "trajectories.npz", **extra)
            if frame_graphs:
                _save_frame_graphs(Path(trajectory_dir) / "frames.npz", frame_graphs)
    totals["wall"] = time.perf_counter() - t_start
    return MotionRun(records, sim, last, sample, totals, traj, step_seconds, gabriel_seconds)


def _save_frame_graphs(path: Path, graphs: dict) -> Path:
    """The FMN of each animated configuration as one CSR-like record: ``steps`` (F,),
    ``edge_ptr`` (F+1,), ``edges`` (E, 2) int32 and ``kinds`` (E,) int8 concatenated."""
    from ..core.csr import offsets

    steps = np.array(sorted(graphs), dtype=np.int64)
    counts = np.array([len(graphs[k][0]) for k in steps], dtype=np.int64)
    edges = np.concatenate([graphs[k][0] for k in steps]).reshape(-1, 2)
    kinds = np.concatenate([graphs[k][1] for k in steps]).astype(np.int8)
    return save_npz(path, steps=steps, edge_ptr=offsets(counts), edges=edges, kinds=kinds)


def _record(k, t, res: StepResult, prev_edges, gab, sim: Simulation, sample, metrics) -> dict:
    """The metrics of configuration ``k``; ``prev_edges``: the FMN edges of configuration
    ``k - 1`` (None for the first), for the churn; ``sample``: None (exact efficiency), the
    source sample, or False (efficiency not due: NaN). The sampled efficiency, components,
    edge lengths, churn and closest pair come from the kernels of
    :mod:`fmnbench.metrics.step_sampling` (one pass over the edges for their lengths and the
    churn, one CSR build for the searches)."""
    from ..metrics.step_sampling import (
        HopSampler,
        component_count,
        edge_lengths_shared,
        min_pair_distance,
    )

    g = res.graph
    n = sim.n
    nan = float("nan")
    if sample is None:
        eff, se, m = metrics.efficiency(g, "hop"), 0.0, n
    elif sample is False:
        eff, se, m = nan, nan, 0
    else:
        eff, se = HopSampler(g).efficiency(sample)
        m = len(sample)
    lengths, shortest, longest, kept = edge_lengths_shared(g, prev_edges)
    ch = churn_counts(None if prev_edges is None else len(prev_edges), g.n_edges, kept)
    rec = dict(
        step=k, time=t, n_robots=n, n_edges=g.n_edges, n_components=component_count(g),
        components_paper=int(g.meta.get("components_paper", -1)),
        n_bridge_edges=int(g.meta.get("n_bridge_edges", 0)),
        efficiency_hop=float(eff), efficiency_hop_se=float(se), efficiency_sources=m,
        edges_kept=ch["kept"], edges_added=ch["added"], edges_removed=ch["removed"],
        edge_jaccard=ch["jaccard"], edge_survival=ch["survival"],
        edge_mean=float(lengths.mean()) if len(lengths) else nan,
        edge_max=longest,
        at_goal_fraction=float(sim.frozen.mean()),
        min_robot_distance=min_pair_distance(res.positions, shortest if len(lengths) else None,
                                             tree=g.meta.get("tree")),
        phi_mean=float(res.phi.mean()),
        fmm_s=res.timings["fmm"], tree_s=res.timings["tree"], fmn_s=res.timings["fmn"],
        step_s=res.timings["fmm"] + res.timings["tree"] + res.timings["fmn"],
        gabriel_s=nan, gabriel_edges=nan, gabriel_kept=nan, gabriel_jaccard=nan,
        gabriel_survival=nan, **dict.fromkeys(RANGE_FIELDS, nan),
    )
    if gab is not None:
        rec.update(gabriel_s=gab["s"], gabriel_edges=gab["edges"], gabriel_kept=gab["kept"],
                   gabriel_jaccard=gab["jaccard"], gabriel_survival=gab["survival"])
    return rec


def _range_record(res: StepResult, keeper, state: dict, keep_s: float) -> dict:
    """The radio-range columns (:data:`RANGE_FIELDS`) of one recorded configuration."""
    from .connectivity import range_measures

    # the lambda2 method's own UDG(R) spectrum when it was taken at these positions
    known = keeper.spectrum
    if known is not None and not np.array_equal(keeper.spectrum_at, res.positions):
        known = None
    m = range_measures(res.positions, keeper.p.range, res.graph, state["v"], state["solver"],
                       spectrum=known)
    state["v"] = m.fiedler
    return dict(range=keeper.p.range, udg_connected=int(m.connected),
                udg_components=m.n_components, udg_cut_off=m.cut_off, lambda2=m.lambda2,
                rfmn_connected=int(m.rfmn_connected), udg_links=m.n_links,
                protected_links=0 if keeper.links is None else len(keeper.links),
                guard_held=state["held"], keep_s=keep_s,
                path_length_mean=float(state["path"].mean()))


def write_records_csv(path, records) -> Path:
    """The per-step metrics as CSV (columns :data:`RECORD_FIELDS`)."""
    import csv

    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(RECORD_FIELDS)
        for r in records:
            w.writerow([_fmt(r[f]) for f in RECORD_FIELDS])
    return path


def _fmt(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return v


def read_records_csv(path) -> dict:
    """Columns of a metrics CSV as float arrays."""
    import csv

    with open(path) as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(head)}
