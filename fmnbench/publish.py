"""Copy the figures of a results folder into a publication folder and regenerate the claims.

    python -m fmnbench.publish RESULTS_DIR paper_figures

copies ``RESULTS_DIR/figN/figN.png`` (and the PDFs; ``RESULTS_DIR/routing/wide_area_*``) into
``paper_figures/`` and writes
``paper_figures/CLAIMS.md`` and ``claims.json`` from ``RESULTS_DIR/claims/claims.json`` (the
markdown is re-rendered from the JSON, never edited by hand; the claims are computed first with
``fmnbench reproduce claims --out RESULTS_DIR/claims --sources RESULTS_DIR`` when missing).
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from .core.results import write_json, write_text
from .registry import FIGURES

# Every figure with a plot, plus the studies with commands of their own when they were run
# (`fmnbench scale`, `fmnbench resilience`, `fmnbench routing`): every PNG/PDF of their folders.
PUBLISHED = tuple(n for n, e in FIGURES.items() if e.plot is not None) + ("scale", "resilience",
                                                                          "routing")
#: Folders whose figures are named after their study rather than the folder
#: (``results/routing/wide_area_*.png``).
FIGURE_PREFIX = {"routing": "wide_area"}


def copy_figures(results_dir: Path, target: Path) -> list[str]:
    """Copy the PNG/PDF figures of every published folder of ``results_dir`` into ``target``."""
    target.mkdir(parents=True, exist_ok=True)
    written = []
    for fig in PUBLISHED:
        for src in sorted((results_dir / fig).glob("*.p[nd][gf]")):
            if src.name.startswith(FIGURE_PREFIX.get(fig, fig)):
                shutil.copy2(src, target / src.name)
                written.append(str(target / src.name))
    return written


def publish(results_dir, target) -> list[str]:
    from .experiments.claims_report import render_markdown

    results_dir, target = Path(results_dir), Path(target)
    if not results_dir.is_dir():
        raise ValueError(f"results folder {str(results_dir)!r} does not exist")
    written = copy_figures(results_dir, target)
    cj = results_dir / "claims" / "claims.json"
    if not cj.exists():
        FIGURES["claims"].compute_fn()(results_dir / "claims", progress=False,
                                       sources=results_dir)
    report = json.loads(cj.read_text())
    write_json(target / "claims.json", report)
    write_text(target / "CLAIMS.md", render_markdown(report))
    written += [str(target / "claims.json"), str(target / "CLAIMS.md")]
    return written


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m fmnbench.publish RESULTS_DIR TARGET_DIR",
              file=sys.stderr)
        return 2
    try:
        paths = publish(*argv)
    except ValueError as exc:
        print(f"Error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
