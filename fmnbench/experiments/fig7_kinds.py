"""Figure 7's motion-kinds study: the paper's FMN, the stable FMN (h = ``kinds_h``) and Gabriel
on every kind of motion of :mod:`fmnbench.motion.kinds` (drift + noise, convergence to the
scenario's goals, crossing flows, rotation, expansion and contraction, the pedestrian
corridor), over seeded runs, through :func:`fmnbench.motion.track_run.run_track`.

Each (kind, run) is cached (resumable); the summary holds per kind and run the means over the
run's steps of survival, eff_per_edge and build_s per family, and per kind the paired 95 %
bootstrap intervals of stable FMN - FMN and stable FMN - Gabriel survival and of the stable
FMN's hop efficiency per edge relative to the FMN's (:func:`paired_kinds`).
"""

from __future__ import annotations

import numpy as np

QUANTITIES = ("survival", "eff_per_edge", "build_s")


def families(h: float) -> tuple[str, ...]:
    from ..motion.track_run import stable_name

    return ("fmn", stable_name(h), "gabriel")


def kind_run(kind: str, robots: int, steps: int, seed: int, h: float) -> dict:
    """One run of ``kind``: the per-family means over its steps (the first step, whose build
    time holds the compilation, left out of the build time)."""
    from ..motion import kinds
    from ..motion.track_run import run_track

    fams = families(h)
    res = run_track(kinds.frames(kind, robots, steps, seed), fams,
                    extra=kinds.extra_points(kind))
    out = {"agents": np.float64(np.mean([r["agents"] for r in res["rows"]]))}
    for f in fams:
        rows = [r for r in res["rows"] if r["family"] == f]
        for q in QUANTITIES:
            v = np.array([r[q] for r in (rows[1:] if q == "build_s" else rows)], np.float64)
            out[f"{q}_{f}"] = np.float64(np.nanmean(v) if q != "build_s" else np.median(v))
    return out


def run_kinds(cfg: dict, out, progress=True) -> dict:
    """Every kind's runs (cached under ``out/cache``): ``{kind: [per-run means]}``."""
    from pathlib import Path

    from tqdm import tqdm

    from ..core.results import TrialStore, config_key
    from ..core.seeds import rng

    key = {k: cfg[k] for k in ("seed", "robots", "steps", "kinds", "kinds_h", "eps")}
    store_key = config_key({**key, "study": "kinds"})
    store = TrialStore(Path(out) / "cache" / f"kinds_{store_key}", store_key)
    result = {}
    jobs = [(k, i) for k in cfg["kinds"] for i in range(cfg["runs"])]
    for n, (kind, i) in enumerate(tqdm(jobs, desc="fig7 kinds", disable=not progress)):
        if not store.done(n):
            seed = int(rng(cfg["seed"], "motion_kinds", i).integers(2**31))
            store.save(n, **kind_run(kind, cfg["robots"], cfg["steps"], seed, cfg["kinds_h"]))
        result.setdefault(kind, []).append({k: float(v) for k, v in store.load(n).items()})
    return result


def paired_kinds(per_kind: dict, h: float, seed: int) -> dict:
    """Per kind: the mean survival per family and the paired intervals (module docstring)."""
    from ..core.seeds import rng
    from ..core.stats import paired_verdict

    fmn, stable, gab = families(h)
    out = {}
    for j, (kind, runs) in enumerate(per_kind.items()):
        def col(k, runs=runs):
            return np.array([r[k] for r in runs])

        out[kind] = {
            "runs": len(runs),
            "agents_mean": float(col("agents").mean()),
            "survival_mean": {f: float(col(f"survival_{f}").mean()) for f in (fmn, stable, gab)},
            "eff_per_edge_vs_fmn": float((col(f"eff_per_edge_{stable}")
                                          / col(f"eff_per_edge_{fmn}")).mean()),
            "build_vs_fmn": float((col(f"build_s_{stable}") / col(f"build_s_{fmn}")).mean()),
            "paired": [
                paired_verdict(col(f"survival_{stable}") - col(f"survival_{fmn}"),
                               rng(seed, "bootstrap", 7000 + 3 * j),
                               f"{kind}: link survival {stable} - {fmn}"),
                paired_verdict(col(f"survival_{stable}") - col(f"survival_{gab}"),
                               rng(seed, "bootstrap", 7001 + 3 * j),
                               f"{kind}: link survival {stable} - {gab}"),
                paired_verdict(np.log(col(f"eff_per_edge_{stable}")
                                      / col(f"eff_per_edge_{fmn}")) - np.log(0.95),
                               rng(seed, "bootstrap", 7002 + 3 * j),
                               f"{kind}: log(hop efficiency per edge {stable} / {fmn}) - "
                               "log 0.95"),
            ],
        }
    return out
