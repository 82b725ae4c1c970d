"""Stacked per-trial arrays of a sweep, and the quantities derived from them.

A sweep (:mod:`fmnbench.experiments.sweep`) saves, per trial and family, one value per radius
for each of :data:`PER_R`; stacked over trials (``sweep.npz``) each key is a (trials, r) array.
The experiments (CSV summaries, claims) and the plots read them through these functions, so
a derived quantity is defined once.
"""

from __future__ import annotations

import numpy as np

#: The families of the sweeps, as they appear in the saved keys (``edges_RGG``, ...).
FAMILIES = ("RGG", "RD", "RG", "RFMN")
#: Per-radius quantities saved for each family.
PER_R = ("edges", "eff_hop", "eff_euclidean", "se_euclidean", "energy_uni", "energy_omni",
         "components")
#: Spreads over trials a band can show.
BANDS = ("q10-q90", "q25-q75", "sd", "minmax")
BAND_LABEL = {"q10-q90": "10-90 % band", "q25-q75": "25-75 % band", "sd": "±1 sd band",
              "minmax": "min-max band"}


def stack(trials, key: str) -> np.ndarray:
    """(trials, ...) array of ``key`` from a list of trial dicts or an already stacked dict
    (the saved ``sweep.npz``)."""
    if isinstance(trials, dict):
        return np.asarray(trials[key])
    return np.stack([np.asarray(t[key]) for t in trials])


def derived(trials, name: str, quantity: str) -> np.ndarray:
    """(trials, r) array of a saved or derived quantity of family ``name``: ``eff_hop``,
    ``eff_per_edge_hop``, ``eff_per_energy_uni_euclidean``, ``energy_omni``, ... (a ratio with a
    zero denominator is 0)."""
    if quantity.startswith("eff_per_edge_"):
        eff = stack(trials, f"eff_{quantity[len('eff_per_edge_'):]}_{name}")
        e = stack(trials, f"edges_{name}")
    elif quantity.startswith("eff_per_energy_"):
        en, m = quantity[len("eff_per_energy_"):].split("_")
        eff = stack(trials, f"eff_{m}_{name}")
        e = stack(trials, f"energy_{en}_{name}")
    else:
        return stack(trials, f"{quantity}_{name}")
    return np.where(e > 0, eff / np.where(e > 0, e, 1), 0.0)


def band(values: np.ndarray, kind: str):
    """(centre, low, high) over axis 0: the mean and the spread ``kind`` (one of :data:`BANDS`)."""
    mean = values.mean(axis=0)
    if kind == "sd":
        sd = values.std(axis=0, ddof=1) if len(values) > 1 else np.zeros_like(mean)
        return mean, mean - sd, mean + sd
    q = {"q10-q90": (10, 90), "q25-q75": (25, 75), "minmax": (0, 100)}[kind]
    return mean, np.percentile(values, q[0], axis=0), np.percentile(values, q[1], axis=0)


def families_of(trials) -> tuple[str, ...]:
    """The families of a sweep's trials (a list of trial dicts or the stacked ``sweep.npz``):
    :data:`FAMILIES`, then the topology-control families the sweep added (``[sweep] topology``),
    in their saved order."""
    keys = trials.keys() if isinstance(trials, dict) else trials[0].keys()
    extra = [k[len("total_edges_"):] for k in keys if k.startswith("total_edges_")]
    return FAMILIES + tuple(f for f in extra if f not in FAMILIES)


def degree_matrix(trials: list[dict], name: str) -> np.ndarray:
    """(trials, max degree + 1) degree counts, zero padded."""
    width = max(len(t[f"degree_{name}"]) for t in trials)
    m = np.zeros((len(trials), width))
    for i, t in enumerate(trials):
        d = t[f"degree_{name}"]
        m[i, : len(d)] = d
    return m


def load_npz(path) -> dict:
    """A saved ``.npz`` as a dict of arrays."""
    with np.load(path) as f:
        return {k: f[k] for k in f.files}
