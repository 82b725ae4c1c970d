"""Running the shared sweep for Figure 5 or 6 and saving its data next to the figure."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..core.config import CONFIG_DIR, Field, load_config, resolve
from ..core.trialdata import BANDS
from . import sweep as S

FIG6_SCHEMA = {
    "title": Field("str", ""),
    "sweep_config": Field("str", "fig5.toml"),
    "plot": {
        "band": Field("str", "q10-q90", choices=BANDS),
        "degree_r": Field("str", "own_threshold", choices=("own_threshold",)),
        "degree_max": Field("int", 30),
    },
}


def sweep_config_for(name, config=None, quick=False, trials=None, seed=None,
                     scenario=None) -> dict:
    path = Path(config or CONFIG_DIR / f"{name}.toml")
    if name == "fig6":
        c6 = load_config(path, FIG6_SCHEMA)
        cfg = S.load_sweep_config(resolve(c6["sweep_config"], path), quick, trials, seed,
                                  scenario)
        cfg["plot"] = c6["plot"]
        cfg["fig6_file"] = str(path)
        return cfg
    return S.load_sweep_config(path, quick, trials, seed, scenario)


def run_sweep_figure(name, out, config=None, quick=False, trials=None, seed=None, progress=True,
                     max_trials=None, cache=None, executor=None, scenario=None) -> dict:
    from ..core.results import write_json, write_provenance

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = sweep_config_for(name, config, quick, trials, seed, scenario)
    sw = cfg["sweep"]
    t0 = time.perf_counter()
    trials_data = S.run_sweep(sw, out, progress=progress, max_trials=max_trials, desc=name,
                              cache=cache, executor=executor)
    wall = time.perf_counter() - t0
    complete = len(trials_data) == sw["trials"]
    S.save_stacked(trials_data, out / "sweep.npz")
    S.write_csv(trials_data, out / f"{name}_summary.csv", cfg["plot"]["band"])
    times = {k[5:]: float(np.sum(S.stack(trials_data, k))) for k in trials_data[0]
             if k.startswith("time_")}
    summary = {"trials_done": len(trials_data), "trials_requested": sw["trials"],
               "complete": complete, "wall_seconds_this_run": wall,
               "compute_seconds_all_trials": times,
               "sweep_cache": str(S.cache_dir(out, sw, cache)), "radii": S.radii(sw).tolist(),
               "band": cfg["plot"]["band"], "degree_max": cfg["plot"].get("degree_max")}
    write_json(out / "summary.json", summary)
    write_provenance(out, config=cfg, seed=sw["seed"], figure=name, timings=summary,
                     quick=bool(quick))
    return {"cfg": cfg, "summary": summary, "complete": complete}
