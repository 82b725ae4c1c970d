"""What Figures 1-4 share: one instance of the scenario (robots, potential, tree, graphs).

The robots come from the ``scenario_robots`` stream of the root seed; the FMM evaluates the
ambient potential at the robots (sources = the scenario's charges, targets = the robots), and
its tree (robots as vertices, charges as extra points when ``ambient_in_tree``) is the tree of
Figure 1 and the tree the FMN of Figure 2 is built on.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..core.config import CONFIG_DIR, Field, at_least, in_open_unit, load_config, positive, resolve

INSTANCE_SCHEMA = {
    "title": Field("str", ""),
    "scenario": Field("str", "scenario.toml"),
    "seed": Field("int", 20190410),
    "n_robots": Field("int", 0, at_least(0), help="0: the scenario's robots.n"),
    "eps": Field("float", 0.5e-3, in_open_unit),
    "leaf_size": Field("int", 0, at_least(0)),
    "ambient_in_tree": Field("bool", True),
    "r_factor": Field("float", 1.05, positive, help="r = r_factor x connectivity threshold"),
    "r": Field("float", 0.0, at_least(0.0), help="fixed r (0: use r_factor)"),
    "paper_r": Field("float", 0.135, positive, help="the paper's r for Figures 3-4"),
    "quick": {"n_robots": Field("int", 200, at_least(1))},
}


def load_study_config(name: str, schema: dict, path=None, quick=False, seed=None):
    """``(cfg, path)``: a study's TOML (``path``, default the shipped ``<name>.toml``) checked
    against ``schema``, with its ``[quick]`` table applied when ``quick`` and ``seed``
    overriding the file's when given."""
    path = Path(path or CONFIG_DIR / f"{name}.toml")
    cfg = load_config(path, schema)
    if quick:
        cfg.update(cfg["quick"])
    if seed is not None:
        cfg["seed"] = int(seed)
    return cfg, path


def load_instance_config(path, quick=False, seed=None, scenario=None) -> dict:
    """The figure config ``path`` with the ``[quick]`` profile and the CLI's ``seed`` and
    ``scenario`` (a name of :data:`fmnbench.motion.scenario.NAMED` or ``READINGS``, or a TOML
    path) applied."""
    from ..motion.scenario import scenario_choice

    path = Path(path)
    cfg = load_config(path, INSTANCE_SCHEMA)
    if quick:
        cfg["n_robots"] = cfg["quick"]["n_robots"]
    if seed is not None:
        cfg["seed"] = int(seed)
    if scenario is not None:
        where, keys = scenario_choice(scenario)  # uniform: ambient_in_tree = false
        cfg.update(keys, scenario=str(where))
    else:
        cfg["scenario"] = str(resolve(cfg["scenario"], path))
    cfg["file"] = str(path)
    return cfg


def start_instance(name: str, out, config, quick, seed, scenario, graphs=(),
                   betweenness=False) -> tuple[Path, dict, dict, dict]:
    """What every instance figure starts with: its folder, config, instance and base arrays
    (``(out, cfg, inst, arrays)``)."""
    from ..core.config import CONFIG_DIR

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_instance_config(config or CONFIG_DIR / f"{name}.toml", quick, seed, scenario)
    inst = build_instance(cfg, graphs=graphs, betweenness=betweenness)
    return out, cfg, inst, save_instance_base(out, inst)


def source_label(path, out) -> str:
    """``path`` relative to the run's folder ``out`` where it lies inside it (so a report reads
    the same wherever the run's folder is), else as given."""
    try:
        return Path(path).resolve().relative_to(Path(out).resolve()).as_posix()
    except ValueError:
        return str(path)


#: The studies a claims run reads from ``sources`` (name, the files that must be there), and
#: computes into its own ``out`` when they are not (see :func:`saved_or_computed`).
CLAIM_SOURCES = (("fig7", ("summary.json",)), ("fig8", ("summary.json",)),
                 ("topology", ("summary.json", "topology.npz")),
                 ("resilience", ("resilience.json",)), ("routing", ("wide_area.json",)))


def saved_source(sources, name: str) -> Path | None:
    """``<sources>/<name>`` when it holds every file :data:`CLAIM_SOURCES` lists for study
    ``name``, else None (``sources`` None: nothing saved)."""
    if sources is None:
        return None
    folder = Path(sources) / name
    return folder if all((folder / f).is_file() for f in dict(CLAIM_SOURCES)[name]) else None


def missing_claim_sources(sources) -> list[str]:
    """The studies of :data:`CLAIM_SOURCES` that ``sources`` (a folder, or None) lacks: a
    claims run computes each of them itself."""
    return [name for name, _ in CLAIM_SOURCES if saved_source(sources, name) is None]


def saved_or_computed(sources, name: str, file_name: str, out, compute) -> tuple[dict, str]:
    """The JSON summary of study ``name`` that a claims run reads: ``<sources>/<name>/
    <file_name>`` when ``sources`` (a folder of this run's results, e.g. the ``--out`` of
    ``reproduce all``) holds it, else the one ``compute(<out>/<name>)`` writes (the studies
    resume from their caches there, so a rerun into the same ``out`` costs little). Never a
    folder the run was not given, such as the current one. The summary is read back from its
    file, so a computed and a saved one look alike (strict JSON: null for non-finite values).
    Returns (summary, where it came from)."""
    import json

    if sources is not None:
        p = Path(sources) / name / file_name
        if p.is_file():
            return json.loads(p.read_text()), str(p)
    where = Path(out) / name
    compute(where)
    p = where / file_name
    return json.loads(p.read_text()), f"{source_label(p, out)} (computed by this run)"


def build_instance(cfg: dict, graphs=("fmn",), betweenness=False) -> dict:
    """Robots, potential, tree and the requested graphs of the scenario instance.

    ``graphs`` is a subset of ``fmn``, ``rgg``, ``delaunay``, ``gabriel``; RGG and the
    restrictions use r = ``cfg["r"]`` or ``r_factor`` x the robots' connectivity threshold.
    """
    from ..graphs.fmn_rules import fmn
    from ..graphs.proximity import connectivity_threshold, delaunay, gabriel, restrict, rgg
    from ..motion.scenario import load_scenario, scenario_robots
    from ..tree.build import quadtree

    t = {}
    scen = load_scenario(cfg["scenario"])
    n = cfg["n_robots"] or scen.n_robots
    robots = scenario_robots(scen, cfg["seed"], n)
    xy, q = scen.charges()
    t0 = time.perf_counter()
    phi, grad, res = scen.potential_and_gradient(robots, eps=cfg["eps"],
                                                 leaf_size=cfg["leaf_size"] or None)
    t["fmm"] = time.perf_counter() - t0
    tree = res.tree
    if not cfg["ambient_in_tree"]:
        tree = quadtree(robots, eps=cfg["eps"], leaf_size=cfg["leaf_size"] or None)
    out = {"scenario": scen, "robots": robots, "charges_xy": xy, "charges_q": q,
           "charge_kind": scen.charge_kind, "phi": phi, "grad": grad, "tree": tree, "timings": t}
    thr = connectivity_threshold(robots)
    r = cfg["r"] if cfg["r"] > 0 else cfg["r_factor"] * thr
    out["threshold"], out["r"] = thr, r
    if "fmn" in graphs:
        t0 = time.perf_counter()
        out["fmn"] = fmn(robots, tree=tree)
        t["fmn"] = time.perf_counter() - t0
        if betweenness:
            from ..metrics.path_efficiency import betweenness as bc

            t0 = time.perf_counter()
            out["betweenness"] = bc(out["fmn"])
            t["betweenness"] = time.perf_counter() - t0
        out["rfmn"] = restrict(out["fmn"], r)
    if "rgg" in graphs:
        out["rgg"] = rgg(robots, r)
    if "delaunay" in graphs:
        t0 = time.perf_counter()
        out["delaunay"] = delaunay(robots)
        out["rd"] = restrict(out["delaunay"], r)
        t["delaunay"] = time.perf_counter() - t0
    if "gabriel" in graphs:
        t0 = time.perf_counter()
        out["gabriel"] = gabriel(robots)
        out["rg"] = restrict(out["gabriel"], r)
        t["gabriel"] = time.perf_counter() - t0
    return out


def save_instance_base(out: Path, inst: dict) -> dict:
    """Arrays every figure of the instance stores: robots, charges, leaf boxes."""
    tree = inst["tree"]
    kind = inst["charge_kind"]
    from ..core.results import save_table

    save_table(out / "charges.csv", np.column_stack([inst["charges_xy"], inst["charges_q"], kind]),
               "x,y,q,kind(0=goal;1=obstacle)")
    save_table(out / "robots.csv", np.column_stack([inst["robots"], inst["phi"], inst["grad"]]),
               "x,y,phi,dphi_dx,dphi_dy")
    return {
        "robots": inst["robots"], "charges_xy": inst["charges_xy"], "charges_q": inst["charges_q"],
        "charge_kind": kind, "phi": inst["phi"], "grad": inst["grad"],
        "leaf_rects": tree.leaf_rectangles(), "threshold": np.float64(inst["threshold"]),
        "r": np.float64(inst["r"]),
        "root": np.array([*tree.root_center, tree.root_side]),
        "scenario_name": np.str_(inst["scenario"].name),
    }


def write_outputs(out: Path, name: str, arrays: dict, cfg: dict, summary: dict, timings: dict,
                  quick: bool = False):
    from ..core.results import save_npz, write_json, write_provenance

    save_npz(out / f"{name}_data.npz", **arrays)
    write_json(out / "summary.json", summary)
    write_provenance(out, config=cfg, seed=cfg.get("seed"), figure=name, timings=timings,
                     quick=bool(quick))
