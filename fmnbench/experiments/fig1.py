"""Figure 1: the toy scenario (charges, robots, -grad phi) and its quad-tree."""

from __future__ import annotations

import numpy as np

from .common import start_instance, write_outputs

NAME = "fig1"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    out, cfg, inst, arrays = start_instance(NAME, out, config, quick, seed, scenario)
    tree = inst["tree"]
    s = tree.summary()
    arrays["summary"] = np.array([s["n_leaves"], s["depth"], s["leaf_size"]])
    arrays["ambient_in_tree"] = np.bool_(cfg["ambient_in_tree"])
    summary = {"tree": s, "n_robots": len(inst["robots"]),
               "n_charges": len(inst["charges_q"]), "total_charge": float(inst["charges_q"].sum()),
               "fmm_seconds": inst["timings"]["fmm"]}
    write_outputs(out, NAME, arrays, cfg, summary, inst["timings"], quick)
    return {"summary": summary}
