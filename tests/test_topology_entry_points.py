"""``fmnbench graph --family`` for the topology-control families, and their name registry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import fmnbench as fb
from fmnbench.cli import graph as graph_cli
from fmnbench.cli.main import cli
from fmnbench.core.config import CONFIG_DIR
from fmnbench.graphs.topology_families import NEEDS_RANGE, TOPOLOGY, build_topology


def test_cli_lists_every_topology_family():
    assert set(graph_cli.TOPOLOGY) == set(TOPOLOGY)


@pytest.mark.parametrize("family", TOPOLOGY)
def test_graph_command_builds_each_family(tmp_path, family):
    res = CliRunner().invoke(cli, ["graph", "--random", "150", "--seed", "2", "--family", family,
                                   "--k", "4", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    m = json.loads((tmp_path / "metrics.json").read_text())
    pts = np.random.default_rng(np.random.SeedSequence(2)).uniform(-1.0, 1.0, (150, 2))
    r = fb.connectivity_threshold(pts) if family in NEEDS_RANGE else None
    assert m["r"] == r
    assert m["edges"] == build_topology(family, pts, r, k=4).n_edges


def test_graph_command_radio_range_and_options(tmp_path):
    res = CliRunner().invoke(cli, ["graph", "--random", "120", "--family", "cbtc", "--r", "0.4",
                                   "--alpha", "1.5", "--shrink-back", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    pts = np.random.default_rng(np.random.SeedSequence(0)).uniform(-1.0, 1.0, (120, 2))
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["edges"] == fb.cbtc(pts, 0.4, 1.5, shrink_back=True).n_edges
    res = CliRunner().invoke(cli, ["graph", "--random", "50", "--family", "beta", "--beta", "3",
                                   "--out", str(tmp_path)])
    assert res.exit_code != 0 and "beta must be in" in res.output
    assert "Traceback" not in res.output


def test_registry_refuses_unknown_and_unranged():
    with pytest.raises(ValueError, match="family must be one of"):
        build_topology("nope", np.zeros((3, 2)))
    with pytest.raises(ValueError, match="needs a finite radio range"):
        build_topology("lmst", np.zeros((3, 2)))


@pytest.mark.slow
def test_fig7_tracks_topology_families_in_motion(tmp_path):
    from fmnbench.experiments import fig7
    from fmnbench.plots import fig7 as fig7_plot

    cfg = (Path(CONFIG_DIR) / "fig7.toml").read_text().replace(
        "topology = []", 'topology = ["XTC", "YAO6"]')
    cfg = cfg.replace('scenario = "scenario.toml"',
                      f'scenario = "{Path(CONFIG_DIR) / "scenario.toml"}"')
    path = tmp_path / "fig7.toml"
    path.write_text(cfg)
    summary = fig7.run(tmp_path / "out", config=path, quick=True, trials=1,
                       progress=False)["summary"]
    assert summary["families"][-2:] == ["XTC", "YAO6"]
    d = np.load(tmp_path / "out" / "dynamics.npz")
    for f in ("XTC", "YAO6"):
        surv = d[f"survival_{f}"]
        assert np.isnan(surv[0]) and ((surv[1:] >= 0) & (surv[1:] <= 1)).all()
    assert fig7_plot.plot(tmp_path / "out")
    with pytest.raises(ValueError, match="unknown moving topology family"):
        from fmnbench.motion.link_dynamics import family_names

        family_names((), ["LMST"])
