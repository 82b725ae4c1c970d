"""``fmnbench resilience``: R3 protection on the local domains of the FMN and the baselines.

Per trial (robots drawn from the scenario with the stream ``resilience``/trial): one quad-tree
(the scenario's charges as extra points), the FMN on it, D, G, and RD(r), RG(r) with r the
robots' connectivity threshold (or ``radius``). The tree's domains (maximal boxes of at most
``domain_size`` robots) are shared by every family. For each domain and family: size, edge
connectivity λ, whether λ >= F+1 for F = 1, 2, 3 and, with ``augment``, the shortest non-edges
that make it (F+1)-edge-connected (count, energy Σd²).

On every (F+1)-connected local subgraph (the augmented one where the family's own is not), for
each capacity model (``uniform``: 1 per link; ``shannon``: log2(1 + snr0 (d0/d)^alpha)) and the
uniform all-to-all demand scaled by ``load``: the R3 plan (μ, LP time) and, for every failure
set of <= F links (a seeded sample of ``failure_sets`` when there are more, flagged):
R3's post-failure MLU and delivered fraction, the reconfiguration time, the delivered fraction
without protection; on the first ``recompute_sets`` of them the re-solved min-MLU optimum and
its solve time. A timing study times the LP (and reconfiguration) on FMN subgraphs of
``timing_sizes`` robots for ``timing_F``.

Trials are cached one ``.npz`` each (TrialStore keyed by the config), so a run resumes.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..core.config import Field, at_least, positive, resolve
from .run_tables import comma_names, load_run_table, run_table_key

ALL_FAMILIES = ("FMN", "RD", "RG", "D", "G")
CAPACITY_MODELS = ("uniform", "shannon")

_RUN = {
    "scenario": Field("str", "scenario.toml"),
    "seed": Field("int", 20190410),
    "robots": Field("int", 1000, at_least(10)),
    "trials": Field("int", 1, at_least(1)),
    "F": Field("int", 1, at_least(1)),
    "domain_size": Field("int", 50, at_least(3)),
    "families": Field("str", "FMN,RD,RG,D,G"),
    "eps": Field("float", 0.5e-3, positive),
    "radius": Field("float", 0.0, at_least(0), help="0: the connectivity threshold"),
    "load": Field("float", 0.2, positive),
    "capacity": Field("str", "uniform,shannon"),
    "snr0": Field("float", 100.0, positive),
    "d0": Field("float", 0.1, positive),
    "alpha": Field("float", 2.0, positive),
    "augment": Field("bool", True),
    "failure_sets": Field("int", 200, at_least(1)),
    "recompute_sets": Field("int", 4, at_least(0)),
    "timing_sizes": Field("str", "10,25,50,100,200"),
    "timing_F": Field("str", "1,2,3"),
    "lp_max_variables": Field("int", 150000, at_least(1)),
    "workers": Field("int", 0, at_least(0), help="processes for the domains; 0: CPU count"),
}
SCHEMA = {"title": Field("str", ""), "run": _RUN,
          "quick": {k: Field(v.kind, None, v.check) for k, v in _RUN.items()}}


def _ints(spec: str, name: str) -> list[int]:
    try:
        vals = [int(s) for s in str(spec).split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"{name} must be a comma list of integers; got {spec!r}") from None
    if not vals or min(vals) < 1:
        raise ValueError(f"{name} must list integers >= 1; got {spec!r}")
    return vals


def load_resilience_config(path=None, quick=False, **overrides) -> dict:
    """The ``[run]`` table of ``configs/resilience.toml`` (``[quick]`` applied with ``quick``),
    with the command-line overrides that are not None; checked."""
    path, cfg, run = load_run_table(path, "resilience.toml", SCHEMA, quick, overrides)
    for key, lo in (("robots", 10), ("trials", 1), ("F", 1), ("domain_size", 3)):
        if isinstance(run[key], bool) or not isinstance(run[key], int) or run[key] < lo:
            raise ValueError(f"{key} must be an integer >= {lo}; got {run[key]!r}")
    if run["F"] > 3:
        raise ValueError(f"F must be 1, 2 or 3; got {run['F']}")
    from ..core.limits import check_memory

    check_memory(run["robots"], "robots")
    run["families"] = ",".join(comma_names(run["families"], ALL_FAMILIES, "families"))
    run["capacity"] = ",".join(comma_names(run["capacity"], CAPACITY_MODELS, "capacity"))
    _ints(run["timing_sizes"], "timing_sizes")
    if max(_ints(run["timing_F"], "timing_F")) > 3:
        raise ValueError("timing_F must list values in 1..3")
    run["scenario"] = str(resolve(run["scenario"], path))
    return {"file": str(path), "title": cfg["title"], "run": run, "quick": bool(quick)}


def store_key(run: dict) -> str:
    return run_table_key(run, version=1)


def capacities(graph, model: str, run: dict) -> np.ndarray:
    """Per-link capacity: ``uniform`` 1, or ``shannon`` log2(1 + snr0 (d0/d)^alpha)."""
    if model == "uniform":
        return np.ones(graph.n_edges)
    d = np.maximum(graph.lengths(), 1e-9)
    return np.log2(1.0 + run["snr0"] * (run["d0"] / d) ** run["alpha"])


def family_graphs(points, tree, run: dict, families) -> dict:
    from ..graphs.fmn_rules import fmn
    from ..graphs.proximity import connectivity_threshold, delaunay, gabriel, restrict

    r = run["radius"] or connectivity_threshold(points)
    out = {}
    d = delaunay(points) if {"D", "RD"} & set(families) else None
    g = gabriel(points) if {"G", "RG"} & set(families) else None
    build = {"FMN": lambda: fmn(points, tree=tree), "D": lambda: d, "G": lambda: g,
             "RD": lambda: restrict(d, r), "RG": lambda: restrict(g, r)}
    for f in families:
        out[f] = build[f]()
    return out, float(r)


def _domain_rows(sub, run, F):
    """λ, connectivity for F = 1..3 and the augmentation (edges, energy) to F+1."""
    from ..routing.domains import augment
    from ..routing.r3_plan import edge_connectivity

    lam = edge_connectivity(sub)
    aug = None
    n_added, energy = 0, 0.0
    if lam < F + 1 and run["augment"] and sub.n_nodes >= F + 2:
        aug, added, energy = augment(sub, F + 1)
        n_added = len(added)
    return lam, aug, n_added, energy


def _protect(sub, cap, d, F, run, gen):
    """R3 on one local subgraph: plan row and failure rows."""
    from ..routing.r3_plan import delivered_without_protection, failure_sets, min_mlu, r3

    plan = r3(sub, d, F=F, capacity=cap)
    sets, sampled = failure_sets(sub.n_edges, F, run["failure_sets"], gen)
    order = gen.permutation(len(sets))
    rows = []
    for rank, i in enumerate(order):
        s = sets[i]
        pairs = [tuple(sub.edges[k]) for k in s]
        res = plan.fail(pairs)
        noprot = delivered_without_protection(plan, s)
        opt, opt_s = (min_mlu(sub, d, cap, pairs) if rank < run["recompute_sets"]
                      else (np.nan, np.nan))
        rows.append((len(s), res.mlu, res.delivered, res.seconds, noprot, opt, opt_s))
    return plan, rows, sampled, len(sets)


def _domain_job(task):
    """R3 on one protected local subgraph, for every capacity model (runs in a worker)."""
    from ..routing.r3_plan import uniform_demand

    run, caps, entropy, key, fi, k, augmented, target = task
    d = uniform_demand(target.n_nodes, run["load"])
    plan_rows, fail_rows = [], []
    for ci, model in enumerate(caps):
        gen = np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=key + (fi, ci, k)))
        plan, rows, sampled, n_sets = _protect(target, capacities(target, model, run), d,
                                               run["F"], run, gen)
        plan_rows.append((fi, ci, k, augmented, target.n_nodes, target.n_edges, plan.mu,
                          plan.build_seconds, plan.solve_seconds, int(sampled), n_sets))
        fail_rows += [(fi, ci, k, augmented, *row) for row in rows]
    return plan_rows, fail_rows


def _indexed(job):
    """``(i, fn(task))`` for ``job = (fn, i, task)``: lets results come back in any order."""
    fn, i, task = job
    return i, fn(task)


def _map(fn, tasks, workers: int, progress=None):
    """``map(fn, tasks)`` in order, over ``workers`` spawned processes when > 1 (Taichi, which
    the detour kernel of R3 uses, hangs in a forked child)."""
    if workers <= 1 or len(tasks) < 2:
        for t in tasks:
            yield fn(t)
            if progress is not None:
                progress.update(1)
        return
    from ..core.executors import ExecutorSpec

    done, nxt = {}, 0
    spec = ExecutorSpec("processes", workers=min(workers, len(tasks)), threads=1)
    for _, (i, res) in spec.map(_indexed, [(fn, i, t) for i, t in enumerate(tasks)]):
        done[i] = res
        if progress is not None:
            progress.update(1)
        while nxt in done:
            yield done.pop(nxt)
            nxt += 1


def compute_trial(run: dict, trial: int, progress=None) -> dict:
    from ..core.seeds import rng, stream
    from ..motion.scenario import load_scenario
    from ..routing.domains import induced, local_domains
    from ..tree.build import quadtree

    scen = load_scenario(run["scenario"])
    gen = rng(run["seed"], "resilience", trial)
    pts = scen.sample_robots(run["robots"], gen)
    xy, _ = scen.charges()
    tree = quadtree(pts, eps=run["eps"], extra_points=xy)
    families = run["families"].split(",")
    caps = run["capacity"].split(",")
    graphs, r = family_graphs(pts, tree, run, families)
    dom = local_domains(tree, run["domain_size"])
    F = run["F"]
    K = len(dom)
    out = {"points": pts, "label": dom.label, "rects": dom.rectangles(), "sizes": dom.sizes,
           "radius": np.float64(r)}
    base_ss = stream(run["seed"], "resilience", trial)
    jobs = []
    for fi, fam in enumerate(families):
        lam = np.zeros(K, np.int64)
        n_aug = np.zeros(K, np.int64)
        e_aug = np.zeros(K)
        local_e = []
        for k, m in enumerate(dom.members):
            sub = induced(graphs[fam], m)
            local_e.append(m[sub.edges])
            lam[k], aug, n_aug[k], e_aug[k] = _domain_rows(sub, run, F)
            target = sub if lam[k] >= F + 1 else aug
            if target is not None and target.n_nodes >= 3:
                jobs.append((fi, k, int(target is aug), target))
        out[f"lambda_{fam}"] = lam
        out[f"aug_edges_{fam}"] = n_aug
        out[f"aug_energy_{fam}"] = e_aug
        out[f"edges_{fam}"] = np.concatenate(local_e) if local_e else np.zeros((0, 2), np.int64)
        out[f"energy_{fam}"] = np.float64((graphs[fam].lengths() ** 2).sum())
    tasks = [(run, caps, base_ss.entropy, base_ss.spawn_key, *job) for job in jobs]
    plan_rows, fail_rows = [], []
    for p_rows, f_rows in _map(_domain_job, tasks, run["workers"], progress):
        plan_rows += p_rows
        fail_rows += f_rows
    out["plans"] = np.array(plan_rows, float).reshape(-1, 11)
    out["failures"] = np.array(fail_rows, float).reshape(-1, 11)
    return out


PLAN_COLUMNS = ("family", "capacity", "domain", "augmented", "n", "links", "mu", "build_s",
                "solve_s", "sampled", "failure_sets")
FAIL_COLUMNS = ("family", "capacity", "domain", "augmented", "set_size", "r3_mlu",
                "r3_delivered", "reconfig_s", "noprot_delivered", "recompute_mlu",
                "recompute_s")


def timing_study(run: dict, progress=None) -> list[dict]:
    """LP build+solve and reconfiguration time on FMN subgraphs of the robots nearest the
    centre of the robots, for each size and F (augmented to F+1 where needed); sizes whose LP
    would exceed ``lp_max_variables`` are skipped and reported."""
    from ..core.seeds import rng
    from ..graphs.fmn_rules import fmn
    from ..motion.scenario import load_scenario
    from ..routing.domains import augment, induced
    from ..routing.r3_lp import lp_variables
    from ..routing.r3_plan import edge_connectivity, min_mlu, r3, uniform_demand

    scen = load_scenario(run["scenario"])
    pts = scen.sample_robots(run["robots"], rng(run["seed"], "resilience", 0))
    g = fmn(pts, eps=run["eps"], extra_points=scen.charges()[0])
    centre = np.median(pts, axis=0)
    near = np.argsort(np.hypot(*(pts - centre).T), kind="stable")
    # The first F = 1 plan in a process compiles the detour kernel: pay it before timing.
    from ..core.graph import Graph

    k4 = Graph.from_edges(np.eye(4, 2), [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    r3(k4, uniform_demand(4, run["load"]), F=1)
    rows = []
    for size in _ints(run["timing_sizes"], "timing_sizes"):
        sub = induced(g, np.sort(near[:min(size, len(pts))]))
        lam = edge_connectivity(sub)
        for F in _ints(run["timing_F"], "timing_F"):
            row = {"size": sub.n_nodes, "F": F, "lambda": lam}
            target, added = sub, 0
            if lam < F + 1:
                target, extra, _ = augment(sub, F + 1)
                added = len(extra)
            n = target.n_nodes
            nvar = lp_variables(n, target.n_edges, F)
            row.update(links=target.n_edges, augmented_edges=added, variables=nvar)
            if nvar > run["lp_max_variables"]:
                row["skipped"] = f"LP has {nvar} variables > lp_max_variables"
            else:
                d = uniform_demand(n, run["load"])
                plan = r3(target, d, F=F)
                k = int(np.argmax(plan.base.sum(0).reshape(-1, 2).sum(1)))  # busiest link
                pair = [tuple(target.edges[k])]
                reps = [plan.fail(pair).seconds for _ in range(7)]
                _, opt_s = min_mlu(target, d, 1.0, pair)
                row.update(mu=plan.mu, build_s=plan.build_seconds, solve_s=plan.solve_seconds,
                           lp_s=plan.build_seconds + plan.solve_seconds,
                           reconfig_s=float(np.median(reps)), recompute_s=opt_s,
                           speedup=opt_s / float(np.median(reps)))
            rows.append(row)
            if progress is not None:
                progress.update(1)
    return rows


def _frac(lam, sizes, k):
    ok = sizes >= 2
    return float((lam[ok] >= k).mean()) if ok.any() else float("nan")


def summarise(run: dict, trials: list[dict], timing: list[dict]) -> dict:
    families = run["families"].split(",")
    caps = run["capacity"].split(",")
    sizes = np.concatenate([t["sizes"] for t in trials])
    fam = {}
    for fi, f in enumerate(families):
        lam = np.concatenate([t[f"lambda_{f}"] for t in trials])
        aug_e = np.concatenate([t[f"aug_energy_{f}"] for t in trials])
        aug_n = np.concatenate([t[f"aug_edges_{f}"] for t in trials])
        energy = float(np.mean([t[f"energy_{f}"] for t in trials]))
        row = {"domains": int(sizes.size),
               "lambda_counts": np.bincount(lam, minlength=5).tolist(),
               **{f"fraction_connected_F{F}": _frac(lam, sizes, F + 1) for F in (1, 2, 3)},
               **{f"robot_fraction_connected_F{F}": float(sizes[lam >= F + 1].sum() /
                                                           sizes.sum()) for F in (1, 2, 3)},
               "augmented_domains": int((aug_n > 0).sum()),
               "augment_edges": int(aug_n.sum()), "augment_energy": float(aug_e.sum()),
               "family_energy": energy,
               "augment_energy_fraction": float(aug_e.sum() / len(trials) / energy)
               if energy > 0 else float("nan")}
        for ci, c in enumerate(caps):
            P = np.concatenate([t["plans"] for t in trials])
            R = np.concatenate([t["failures"] for t in trials])
            P = P[(P[:, 0] == fi) & (P[:, 1] == ci)]
            R = R[(R[:, 0] == fi) & (R[:, 1] == ci)]
            if not len(P):
                continue
            rec = R[~np.isnan(R[:, 9])]
            row[c] = {"plans": int(len(P)), "mu_median": float(np.median(P[:, 6])),
                      "mu_max": float(P[:, 6].max()),
                      "lp_seconds_median": float(np.median(P[:, 7] + P[:, 8])),
                      "lp_seconds_max": float((P[:, 7] + P[:, 8]).max()),
                      "failure_sets": int(len(R)), "sampled_domains": int(P[:, 9].sum()),
                      "r3_mlu_median": float(np.median(R[:, 5])),
                      "r3_mlu_max": float(R[:, 5].max()),
                      "r3_delivered_min": float(R[:, 6].min()),
                      "noprot_delivered_median": float(np.median(R[:, 8])),
                      "noprot_delivered_min": float(R[:, 8].min()),
                      "reconfig_seconds_median": float(np.median(R[:, 7])),
                      "reconfig_seconds_max": float(R[:, 7].max()),
                      "recomputed": int(len(rec)),
                      "recompute_mlu_median": float(np.median(rec[:, 9])) if len(rec) else None,
                      "r3_over_recompute_median": float(np.median(rec[:, 5] / rec[:, 9]))
                      if len(rec) else None,
                      "r3_below_recompute": int((rec[:, 5] < rec[:, 9] - 1e-7).sum()),
                      "recompute_seconds_median": float(np.median(rec[:, 10]))
                      if len(rec) else None}
        fam[f] = row
    return {"F": run["F"], "robots": run["robots"], "trials": len(trials),
            "domain_size": run["domain_size"], "domain_sizes": {
                "min": int(sizes.min()), "median": float(np.median(sizes)),
                "max": int(sizes.max())},
            "families": fam, "timing": timing}


def _timing_rows(cached) -> list[dict]:
    """The timing rows of the cache's JSON: ``{"rows": [...]}`` (a bare list before)."""
    return cached["rows"] if isinstance(cached, dict) else cached


def run(out, config=None, quick=False, trials=None, seed=None, progress=True, cfg=None) -> dict:
    """Compute (or resume) the study into ``out``: ``resilience.json``, ``domains.csv``,
    ``plans.csv``, ``failures.csv``, ``timing.csv``, ``resilience.npz`` and provenance."""
    from tqdm import tqdm

    from ..core.results import (
        TrialStore,
        json_text,
        save_npz,
        write_json,
        write_provenance,
        write_text,
    )

    if cfg is None:
        cfg = load_resilience_config(config, quick, trials=trials, seed=seed)
    run_ = cfg["run"]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    key = store_key(run_)
    store = TrialStore(out / "cache" / f"resilience_{key}", key)
    timing_store = TrialStore(out / "cache" / f"resilience_{key}_timing", key)
    todo = [i for i in range(run_["trials"]) if not store.done(i)]
    with tqdm(desc="resilience", disable=not progress, unit="domain") as bar:
        for i in todo:
            if not store.path(i).exists():
                store.save(i, **compute_trial(run_, i, bar))
        timing = timing_store.load(0)
        if timing is None:
            # the rows as read back from the cache, so a resumed run gives the same summary
            text = json_text({"rows": timing_study(run_, bar)})
            timing_store.save(0, json=np.array(text))
            rows = _timing_rows(json.loads(text))
        else:
            rows = _timing_rows(json.loads(str(timing["json"])))
    trials_ = [store.load(i) for i in range(run_["trials"])]
    summary = summarise(run_, trials_, rows)
    summary["seconds"] = time.perf_counter() - t0
    summary["title"] = cfg["title"]
    fams, caps = run_["families"].split(","), run_["capacity"].split(",")
    summary["capacity_models"] = caps
    write_json(out / "resilience.json", summary)
    lines = ["trial,domain,size,family,lambda,connected_F1,connected_F2,connected_F3,"
             "augment_edges,augment_energy"]
    for ti, t in enumerate(trials_):
        for f in fams:
            for k, (s, lam) in enumerate(zip(t["sizes"], t[f"lambda_{f}"])):
                lines.append(f"{ti},{k},{s},{f},{lam},{int(lam >= 2)},{int(lam >= 3)},"
                             f"{int(lam >= 4)},{t[f'aug_edges_{f}'][k]},"
                             f"{t[f'aug_energy_{f}'][k]:.6g}")
    write_text(out / "domains.csv", "\n".join(lines) + "\n")
    for name, cols, key_ in (("plans", PLAN_COLUMNS, "plans"),
                             ("failures", FAIL_COLUMNS, "failures")):
        body = ["trial," + ",".join(cols)]
        for ti, t in enumerate(trials_):
            for r in t[key_]:
                vals = [fams[int(r[0])], caps[int(r[1])]] + [f"{v:.8g}" for v in r[2:]]
                body.append(f"{ti}," + ",".join(vals))
        write_text(out / f"{name}.csv", "\n".join(body) + "\n")
    tcols = ("size", "F", "lambda", "links", "augmented_edges", "variables", "mu", "build_s",
             "solve_s", "lp_s", "reconfig_s", "recompute_s", "speedup", "skipped")
    write_text(out / "timing.csv", ",".join(tcols) + "\n" + "\n".join(
        ",".join(str(r.get(c, "")) for c in tcols) for r in rows) + "\n")
    t = trials_[0]
    save_npz(out / "resilience.npz", families=np.array(fams), capacity_models=np.array(caps),
             points=t["points"], rects=t["rects"], sizes=t["sizes"], label=t["label"],
             plans=np.concatenate([x["plans"] for x in trials_]),
             failures=np.concatenate([x["failures"] for x in trials_]),
             **{f"lambda_{f}": np.concatenate([x[f"lambda_{f}"] for x in trials_])
                for f in fams},
             **{f"lambda0_{f}": t[f"lambda_{f}"] for f in fams},
             **{f"edges_{f}": t[f"edges_{f}"] for f in fams},
             all_sizes=np.concatenate([x["sizes"] for x in trials_]))
    write_provenance(out, config=cfg, seed=run_["seed"], figure="resilience",
                     quick=bool(cfg.get("quick", quick)))
    return summary
