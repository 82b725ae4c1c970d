"""fig8 (network integrity in motion): compute, cache, plot, and its claim."""

import json

import numpy as np
import pytest

from fmnbench.experiments.claims_connectivity import connectivity_claims
from fmnbench.experiments.fig8 import load_fig8_config, run


def _tiny(tmp_path):
    cfg = tmp_path / "fig8.toml"
    cfg.write_text('scenarios = ["scenario_split.toml"]\nmethods = ["none", "tether"]\n'
                   "robots = 40\nsteps = 4\nruns = 2\nrange = 0.7\ngif_scenario = 0\n")
    # the scenario is resolved next to the config, then in the shipped configs
    return cfg


def test_fig8_tiny_run_is_cached_and_plotted(tmp_path):
    from fmnbench.plots.fig8 import plot

    cfg = _tiny(tmp_path)
    out = tmp_path / "out"
    res = run(out, config=cfg, progress=False)
    s = res["summary"]
    assert s["methods"] == ["none", "tether"] and len(s["per_run"][0]) == 2
    d = np.load(out / "connectivity.npz")
    assert d["udg_connected__tether__0"].shape == (2, 5)
    # tether: no component count increase, so a connected start stays connected
    conn = d["udg_connected__tether__0"]
    assert np.all(conn[conn[:, 0] == 1] == 1)
    # cached: a second run loads the same numbers
    again = run(out, config=cfg, progress=False)["summary"]
    assert again["per_run"] == s["per_run"]
    files = plot(out)
    assert any(f.endswith("fig8.png") for f in files) and any(f.endswith(".gif") for f in files)


def test_fig8_config_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('methods = ["none", "magnet"]\n')
    with pytest.raises(ValueError, match="magnet"):
        load_fig8_config(bad)
    bad.write_text("gif_scenario = 5\n")
    with pytest.raises(ValueError, match="gif_scenario"):
        load_fig8_config(bad)


def _summary(tether_conn, none_conn, goal_t=0.9, goal_n=0.8):
    def row(c, g):
        return {"connected_fraction": c, "always_connected": c == 1.0, "final_at_goal": g,
                "mean_lambda2": 0.01, "max_cut_off": 0.0, "path_length": 1.0,
                "median_step_s": 0.01}

    per = [{"none": row(n, goal_n), "tether": row(t, goal_t)}
           for t, n in zip(tether_conn, none_conn, strict=True)]
    return {"methods": ["none", "tether"], "scenarios": ["toy"], "per_run": [per], "runs": len(per),
            "robots": 10, "steps": 5, "range": 0.2}


def test_connectivity_claim_verdicts():
    holds = connectivity_claims(_summary([1.0] * 10, np.linspace(0.2, 0.6, 10)), "x", 1)[0]
    assert holds["verdict"] == "holds"
    assert holds["measured"]["runs_connected_at_every_step"] == {"none": 0, "tether": 10}
    partly = connectivity_claims(_summary([1.0] * 9 + [0.95], np.linspace(0.2, 0.6, 10)), "x",
                                 1)[0]
    assert partly["verdict"] == "holds partly"
    fails = connectivity_claims(_summary(np.linspace(0.1, 0.3, 10), [1.0] * 10), "x", 1)[0]
    assert fails["verdict"] == "does not hold"
    tie = connectivity_claims(_summary([1.0] * 10, [1.0] * 10), "x", 1)[0]
    assert tie["verdict"] == "does not hold"  # not shown better than the plain motion
    json.dumps(holds)  # serialisable for claims.json
