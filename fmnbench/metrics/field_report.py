"""JSON-ready reports of the field's measures for one graph (``fmnbench graph``'s
metrics.json, the sweeps): per-node and per-link summaries, and energies that f64 cannot hold.

:func:`field_summary` gives max and mean of the physical degree and both interferences, the
power cost, the crossings and (against a reference) the stretch. :func:`energy_range_notes`
mends a :func:`fmnbench.metrics.path_efficiency.summary` whose energies left the f64 range
(points at 1e160 have energies near 1e320; at 1e-170 they underflow to 0): such values become
None, their base-10 logarithms are added (``energy_uni_log10``, ...) and a note says why.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.graph import Graph
from .field_measures import (
    crossings,
    energy_log10,
    interference,
    physical_degree,
    power_sum_log2,
)
from .path_stretch import stretch

__all__ = ["field_summary", "energy_range_notes"]

#: log10 of the smallest and largest normal f64.
_LOG10_MIN, _LOG10_MAX = math.log10(2.2250738585072014e-308), math.log10(1.7976931348623157e308)


def _max_mean(a: np.ndarray) -> dict:
    return {"max": int(a.max()) if len(a) else 0, "mean": float(a.mean()) if len(a) else 0.0}


def field_summary(g: Graph, reference=None, stretch_sources=None, seed=None) -> dict:
    """``physical_degree``, ``interference_sender``, ``interference_receiver`` (each
    ``{"max", "mean"}``), ``power_cost`` (alpha = 2, None beyond the f64 range, with
    ``power_cost_log10``), ``crossings`` and, when ``reference`` is given (a Graph or a radius),
    ``stretch`` (length and hop: max and mean over the pairs both graphs connect, the pairs,
    and those ``g`` disconnects)."""
    m, k = power_sum_log2(g, 2.0)
    log10 = math.log10(m) + k * math.log10(2.0) if m else None
    cost = 0.0 if m == 0 else (float(m * 2.0**k) if _LOG10_MIN < log10 < _LOG10_MAX else None)
    out = {
        "physical_degree": _max_mean(physical_degree(g)),
        "interference_sender": _max_mean(interference(g, "sender")),
        "interference_receiver": _max_mean(interference(g, "receiver")),
        "power_cost": cost,
        "power_cost_log10": log10,
        "crossings": crossings(g),
    }
    if reference is not None:
        out["stretch"] = {}
        for weight in ("length", "hop"):
            s = stretch(g, reference, weight=weight, sources=stretch_sources, seed=seed)
            out["stretch"][weight] = {key: s[key] for key in (
                "max_connected", "mean_connected", "pairs", "disconnected", "sources", "exact")}
    return out


def energy_range_notes(summary: dict, g: Graph) -> list[str]:
    """Replace the energies (and efficiencies per energy) of ``summary`` that f64 cannot hold
    by None, add their ``*_log10`` keys, and return notes saying so (empty when all fit)."""
    nulled = []
    for energy in ("uni", "omni"):
        lg = energy_log10(g, energy)
        key = f"energy_{energy}"
        summary[f"{key}_log10"] = lg
        if lg is None:
            continue
        if not _LOG10_MIN < lg < _LOG10_MAX:
            summary[key] = None
            nulled.append(f"{key} = 10^{lg:.6g}")
        for metric in ("hop", "euclidean"):
            eff = summary.get(f"efficiency_{metric}")
            name = f"efficiency_per_energy_{energy}_{metric}"
            if not eff:
                continue
            per = math.log10(eff) - lg
            summary[f"{name}_log10"] = per
            if not _LOG10_MIN < per < _LOG10_MAX:
                summary[name] = None
                nulled.append(f"{name} = 10^{per:.6g}")
    if not nulled:
        return []
    return ["outside the float64 range, reported as null with their log10 in KEY_log10: "
            + ", ".join(nulled)]
