"""Plot of ``fmnbench scale``: log-log wall time vs N for every stage (PNG + PDF)."""

from __future__ import annotations

from pathlib import Path

from .style import save_figure, use_agg

LABELS = {"tree": "quad-tree", "fmm": "FMM (ours)", "fmn": "FMN assembly",
          "delaunay": "Delaunay (scipy)", "gabriel": "Gabriel", "rgg": "RGG",
          "direct": "direct sum", "pyfmmlib": "pyfmmlib FMM",
          "physical_degree": "physical degree (Gabriel)",
          "interference": "interference, both kinds (Gabriel)",
          "crossings": "crossings (Gabriel)", "stretch": "stretch, sampled sources (RG vs RGG)",
          # topology control
          "emst": "EMST", "rng": "RNG", "xtc": "XTC", "yao6": "Yao6", "theta6": "Θ6",
          "knn6": "kNN6", "lmst": "LMST(r)", "cbtc": "CBTC(r)"}

FIELD_STAGES = ("physical_degree", "interference", "crossings", "stretch")


def plot(out) -> list[str]:
    """Draw ``out/scale.json`` (written by the scaling study, `fmnbench scale`) to
    ``out/scale.png`` and ``.pdf``; returns the paths."""
    import json

    out = Path(out)
    summary = json.loads((out / "scale.json").read_text())
    plt = use_agg()

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    slopes = summary.get("slopes", {})
    for stage in summary["stages"]:
        pts = [(r["n"], r["median_s"][stage]) for r in summary["results"]
               if r["median_s"].get(stage, 0) > 0]
        if not pts:
            continue
        n, t = zip(*pts)
        label = LABELS.get(stage, stage)
        if stage in slopes:
            label += f" (slope {slopes[stage]:.2f})"
        # the field's measures dashed: more stages than the colour cycle has colours
        ax.loglog(n, t, "s--" if stage in FIELD_STAGES else "o-", label=label, ms=4)
    ax.set_xlabel("N")
    ax.set_ylabel("median wall time (s)")
    dist = summary.get("config", {}).get("distribution", "")
    ax.set_title(f"Scaling, {dist} points" if dist else "Scaling")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return save_figure(fig, out / "scale")
