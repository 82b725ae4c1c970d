"""The claims report: each claim of the paper, its words, our numbers and a verdict.

Everything here is computed (never hand-written): ``run`` writes ``claims.json`` and
``CLAIMS.md``. Inputs: the fig5/fig6 trial sweep (reused from its cache when present), small
extra studies (connectivity of the paper's rules on uniform, scenario and clustered points; the
tree across the precision table; build costs), the studies of the Remarks and of motion (fig7,
fig8, topology, resilience, routing) and ``scale/scale.json`` read from ``sources`` (a folder of
this run's results, e.g. the ``--out`` of ``reproduce all``) or computed into ``out`` at the
run's size, never from the current folder, and
sensitivity runs over what the paper leaves open (leaf size over the whole eps table, ambient
charges in the tree or not) — those only recompute RFMN, the one family that depends on the tree.
"""

from __future__ import annotations

import time
from pathlib import Path

from ..core.config import CONFIG_DIR, Field, at_least, load_config, positive, resolve
from ..core.trialdata import stack
from . import sweep as S
from .claim_studies import (
    connectivity_study,
    cost_study,
    paper_r_study,
    tree_precision_study,
)
from .claims_report import render_markdown
from .claims_sweep import sweep_claims
from .variants import QUICK_SCHEMA as VARIANT_QUICK
from .variants import SCHEMA as VARIANT_SCHEMA
from .variants import variants_table, where_claims_hold

SCHEMA = {
    "title": Field("str", "Claims"),
    "sweep_config": Field("str", "fig5.toml"),
    "connectivity_trials": Field("int", 100, at_least(1)),
    "clusters": Field("int", 8, at_least(1)),
    "cluster_sigma": Field("float", 0.04, positive),
    "tree_trials": Field("int", 10, at_least(1)),
    "paper_r_draws": Field("int", 200, at_least(1)),
    "variants": VARIANT_SCHEMA,
    "scale_ladder": Field("floats", [1000, 4000, 16000]),
    "scale_json": Field("str", "", help="a scale.json to read (as given, else beside this "
                                        "file); '': <sources>/scale/scale.json, else none"),
    "marginal": Field("float", 0.15, positive, help="'marginally': relative gap below this"),
    "quick": {
        "connectivity_trials": Field("int", 5, at_least(1)),
        "tree_trials": Field("int", 2, at_least(1)),
        "paper_r_draws": Field("int", 5, at_least(1)),
        "variants": VARIANT_QUICK,
        "scale_ladder": Field("floats", [500, 1000]),
    },
}

QUOTES = {
    "best_hop_per_edge": "RFMN(xi;r) performs well (and for hop efficiency per edge, the best) "
                         "for all measures of efficiency.",
    "rfmn_equals_fmn": "Note that RFMN(xi;r) = FMN(xi) for sufficiently large r within the "
                       "range shown.",
    "rgg_most_efficient": "Although RGG(xi;r) is most efficient, this network performance comes "
                          "at a high cost in edges",
    "energy_order": "FMNs continue to perform marginally better than Delaunay graphs and "
                    "marginally worse than Gabriel graphs for energy-normalized measures of "
                    "network efficiency.",
    "connected": "By construction, FMN(xi) is connected",
    "tree_precision": "Varying the desired precision in the FMM has very little effect on this "
                      "tree; as a practical matter it can be assumed unique.",
    "build_cost": "G(xi) and D(xi) are more computationally expensive to construct than "
                  "FMN(xi), and parallelism does not change this.",
    "fmm_linear": "The FMM ... enables the simulation cost to be reduced to O(N)",
    "paper_r": "r = 0.135, slightly above the threshold for connectivity.",
}

#: What every verdict of a ``--quick`` run reads: its samples are too small to decide a claim.
QUICK_VERDICT = "quick: not a verdict"
#: The verdict words of the report (claims, paired comparisons, variant cells, topology).
VERDICT_WORDS = frozenset({"holds", "holds partly", "does not hold", "tie"})


def withhold_verdicts(obj):
    """``obj`` (the report) with every verdict word replaced by :data:`QUICK_VERDICT` and the
    sensitivity summaries (where a claim holds) dropped: a quick run's numbers are shown, its
    verdicts are not given."""
    if isinstance(obj, dict):
        return {k: (None if k == "sensitivity" else withhold_verdicts(v))
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [withhold_verdicts(v) for v in obj]
    return QUICK_VERDICT if isinstance(obj, str) and obj in VERDICT_WORDS else obj


# ---- claims on the sweep ------------------------------------------------------------------
def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        cache=None, executor=None, sources=None) -> dict:
    """The claims report into ``out`` (claims.json, CLAIMS.md, provenance.json). ``sources``:
    a folder of this run's results (its ``fig7/``, ``fig8/``, ``topology/``, ``resilience/``,
    ``routing/``, ``scale/``) to read; a study missing there is computed into ``out/<name>``
    at the run's size (resuming from its cache). With ``quick`` every verdict is withheld
    (:data:`QUICK_VERDICT`)."""
    from ..core.results import write_json, write_provenance, write_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = Path(config or CONFIG_DIR / "claims.toml")
    cfg = load_config(path, SCHEMA)
    if quick:
        quick_cfg = dict(cfg["quick"])
        cfg["variants"].update(quick_cfg.pop("variants"))
        cfg.update(quick_cfg)
    sweep_cfg = S.load_sweep_config(resolve(cfg["sweep_config"], path), quick, trials, seed)
    sw = sweep_cfg["sweep"]
    t0 = time.perf_counter()
    main = S.run_sweep(sw, out, progress=progress, desc="claims sweep", cache=cache,
                       executor=executor)
    data = {key: stack(main, key) for key in main[0] if not key.startswith("degree_")}
    claims = sweep_claims(data, cfg["marginal"], sw["seed"])
    claims["connected"] = connectivity_study(sw, data["components_paper"],
                                             cfg["connectivity_trials"], cfg["clusters"],
                                             cfg["cluster_sigma"])
    claims["tree_precision"] = tree_precision_study(sw, cfg["tree_trials"])
    claims["paper_r"] = paper_r_study(sw["scenario"], sw["n_points"], sw["seed"],
                                      cfg["paper_r_draws"])
    scale_json = (resolve(cfg["scale_json"], path) if cfg["scale_json"] else
                  Path(sources) / "scale" / "scale.json" if sources is not None else None)
    claims["build_cost"], claims["fmm_linear"] = cost_study(sw, cfg["scale_ladder"],
                                                            scale_json, out)
    table = variants_table(sw, main, cfg["variants"], cfg["marginal"], out, progress,
                           cache=cache, executor=executor)
    holds_in = where_claims_hold(table)
    for key, c in claims.items():
        c["sensitivity"] = None
        if key in holds_in:
            vs = {cell[key] for cell in table["cells"]}
            c["sensitivity"] = {"verdicts_over_variants": sorted(vs),
                                "robust": vs == {c["verdict"]},
                                "holds_in": holds_in[key]}
    report = {"trials": len(main), "seed": sw["seed"], "n_points": sw["n_points"],
              "euclidean_sources": sw["euclidean_sources"],
              "claims": [{"id": k, "quote": QUOTES[k], **v} for k, v in claims.items()],
              "variants": table, "seconds": time.perf_counter() - t0}
    from .claims_dynamic import dynamic_claims  # the claims on networks in motion (fig7)
    from .claims_dynamic import load_summary as load_dynamic_summary
    from .claims_resilience import load_summary, resilience_claims  # the Remarks' R3 claims

    where = {"sources": sources, "out": out, "quick": quick, "progress": progress}
    report["claims"] += resilience_claims(*load_summary(**where))
    report["claims"] += dynamic_claims(*load_dynamic_summary(**where), seed=sw["seed"])
    from .claims_wide_area import load_summary as load_wide_area_summary  # issue 23
    from .claims_wide_area import wide_area_claims

    report["claims"] += wide_area_claims(*load_wide_area_summary(**where), seed=sw["seed"])

    # the Remarks' connectivity-keeping potentials (fig8)
    from .claims_connectivity import connectivity_claims
    from .claims_connectivity import load_summary as load_connectivity_summary

    report["claims"] += connectivity_claims(*load_connectivity_summary(**where),
                                            seed=sw["seed"])

    from .claims_topology import load_summary as load_topology_summary  # topology control
    from .claims_topology import topology_claims, topology_section

    report["topology"] = topology_section(*load_topology_summary(**where), seed=sw["seed"])
    report["claims"] += topology_claims(report["topology"])
    report["quick"] = bool(quick)
    if quick:
        report = withhold_verdicts(report)
    from .fig7 import NULL_REASONS

    write_json(out / "claims.json", report, NULL_REASONS)
    write_text(out / "CLAIMS.md", render_markdown(report))
    write_provenance(out, config={"claims": cfg, "sweep": sweep_cfg}, seed=sw["seed"],
                     figure="claims")
    return {"files": [str(out / "CLAIMS.md"), str(out / "claims.json")], "summary": {
        c["id"]: c["verdict"] for c in report["claims"]}}
