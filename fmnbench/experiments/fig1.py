"""Figure 1: the toy scenario (charges, robots, -grad phi) and its quad-tree."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import CONFIG_DIR
from .common import build_instance, load_instance_config, save_instance_base, write_outputs

NAME = "fig1"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_instance_config(config or CONFIG_DIR / f"{NAME}.toml", quick, seed, scenario)
    inst = build_instance(cfg, graphs=())
    tree = inst["tree"]
    arrays = save_instance_base(out, inst)
    s = tree.summary()
    arrays["summary"] = np.array([s["n_leaves"], s["depth"], s["leaf_size"]])
    arrays["ambient_in_tree"] = np.bool_(cfg["ambient_in_tree"])
    summary = {"tree": s, "n_robots": len(inst["robots"]),
               "n_charges": len(inst["charges_q"]), "total_charge": float(inst["charges_q"].sum()),
               "fmm_seconds": inst["timings"]["fmm"]}
    write_outputs(out, NAME, arrays, cfg, summary, inst["timings"])
    return {"summary": summary}
