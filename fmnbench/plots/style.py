"""What every figure shares: the colours of graph families and FMN rules, and figure saving.

Colours follow the paper: RGG black, (R)D red, (R)G magenta, (R)FMN blue; FMN edges by rule as
in its Figure 2 (clique blue, adjacent cyan, isolated red; bridge, our rule, orange).
"""

from __future__ import annotations

from pathlib import Path

from ..core.graph import Kind
from ..core.results import atomic_path

#: Family name (as in the sweeps' saved arrays) -> colour.
FAMILY_COLORS = {"RGG": "black", "RD": "red", "RG": "magenta", "RFMN": "blue",
                 "D": "red", "G": "magenta", "FMN": "blue"}
# topology control (graphs.topology_families.topology_label) and the FMN's clique variants
FAMILY_COLORS.update({"EMST": "#8c564b", "RNG": "#2ca02c", "BETA1.5": "#98df8a", "XTC": "#17becf",
                      "LMST": "#ff7f0e", "LMST∩": "#ffbb78", "YAO6": "#9467bd",
                      "THETA6": "#c5b0d5", "CBTC": "#bcbd22", "KNN6": "#7f7f7f",
                      "MKNN6": "#c7c7c7", "FMN-star": "#1f77b4", "FMN-mst": "#aec7e8",
                      "FMN-gabriel": "#393b79"})
#: The x axis of every plot against the radio range (coordinates are those of the arena).
R_LABEL = "range r (coordinate units; the arena [-1, 1]² has side 2)"
#: Euclidean efficiency is a mean of 1 / distance.
EUCLIDEAN_EFFICIENCY_LABEL = "Euclidean efficiency (1 / coordinate unit)"
#: FMN rule -> colour.
KIND_COLORS = {Kind.CLIQUE: "blue", Kind.ADJACENT: "cyan", Kind.ISOLATED: "red",
               Kind.BRIDGE: "orange"}


def use_agg():
    """The non-interactive backend (figures are only written to files); returns pyplot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: No creation date in the PDFs, so the same data give the same file bytes.
_METADATA = {".png": None, ".pdf": {"CreationDate": None}}


def save_figure(fig, path_stem, dpi: int = 150) -> list[str]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.pdf`` (each written atomically, so identical
    runs writing the same figure never leave a mixed file), close it, return the paths. A
    figure of a quick run (the folder's provenance.json says ``"quick": true``) says so above
    its title (:func:`mark_quick`)."""
    import matplotlib.pyplot as plt

    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    mark_quick(fig, stem.parent)  # every figure is saved beside its run's provenance.json
    out = []
    try:
        for ext, metadata in _METADATA.items():
            p = stem.with_suffix(ext)
            with atomic_path(p) as tmp:
                fig.savefig(tmp, format=ext[1:], dpi=dpi, bbox_inches="tight", metadata=metadata)
            out.append(str(p))
    finally:
        plt.close(fig)
    return out



#: What every figure of a ``--quick`` run says above its title (issue 24).
QUICK_MARK = "quick run (--quick): small sizes, few trials; not the paper's numbers"


def saved_quick(folder) -> bool:
    """Whether the run saved in ``folder`` was a ``--quick`` one: its compute step writes
    ``"quick": true`` into ``provenance.json`` (absent: not quick)."""
    import json

    path = Path(folder) / "provenance.json"
    if not path.is_file():
        return False
    try:
        return json.loads(path.read_text()).get("quick") is True
    except (ValueError, AttributeError):
        return False


def mark_quick(fig, folder) -> bool:
    """A line above everything in ``fig`` saying that the run saved in ``folder`` was a quick
    one (placed above the figure's top edge, which ``bbox_inches="tight"`` takes in, so it
    never overlaps a title). Returns whether the figure was marked."""
    if not saved_quick(folder):
        return False
    fig.text(0.5, 1.0, QUICK_MARK, ha="center", va="bottom", fontsize=10, color="darkred",
             fontweight="bold")
    return True
