import json

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli


def test_top_level_help():
    res = CliRunner().invoke(cli, ["--help"])
    assert res.exit_code == 0 and "graph" in res.output


@pytest.mark.parametrize("name", sorted(cli.commands))
def test_every_subcommand_help(name):
    res = CliRunner().invoke(cli, [name, "--help"])
    assert res.exit_code == 0, res.output
    assert "Usage" in res.output


def test_expected_subcommands_registered():
    assert {"graph", "scale", "reproduce", "motion"} <= set(cli.commands)


def test_graph_random_fmn_with_plot(tmp_path):
    out = tmp_path / "g"
    plot = tmp_path / "fmn.png"
    res = CliRunner().invoke(cli, ["graph", "--random", "300", "--seed", "3", "--family", "fmn",
                                   "--out", str(out), "--plot", str(plot)])
    assert res.exit_code == 0, res.output
    assert plot.exists() and plot.with_suffix(".pdf").exists()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["nodes"] == 300 and metrics["components"] == 1
    lines = (out / "edges.csv").read_text().splitlines()
    assert lines[0] == "i,j,length,kind" and len(lines) - 1 == metrics["edges"]
    assert json.loads((out / "provenance.json").read_text())["seed"] == 3


@pytest.mark.parametrize("family", ["rgg", "rd", "rg", "rfmn", "delaunay", "gabriel"])
def test_graph_families_from_file(tmp_path, family):
    pts = np.random.default_rng(0).uniform(-1, 1, (80, 2))
    f = tmp_path / "pts.csv"
    np.savetxt(f, pts, delimiter=",", header="x,y", comments="")
    res = CliRunner().invoke(cli, ["graph", str(f), "--family", family, "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output


def _one_line_error(res):
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln.strip()]
    assert lines[-1].startswith("Error:"), res.output
    assert "Traceback" not in res.output
    return lines[-1]


def test_graph_nan_file_is_one_line_error(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("0,0\n1,nan\n")
    msg = _one_line_error(CliRunner().invoke(cli, ["graph", str(f), "--out", str(tmp_path)]))
    assert "NaN" in msg


def test_graph_wrong_shape_npy(tmp_path):
    f = tmp_path / "bad.npy"
    np.save(f, np.zeros((4, 3)))
    msg = _one_line_error(CliRunner().invoke(cli, ["graph", str(f), "--out", str(tmp_path)]))
    assert "shape" in msg


def test_graph_negative_r_and_bad_leaf_size(tmp_path):
    base = ["graph", "--random", "50", "--out", str(tmp_path)]
    res = CliRunner().invoke(cli, base + ["--family", "rgg", "--r", "-1"])
    assert ">= 0" in _one_line_error(res)
    assert "leaf_size" in _one_line_error(CliRunner().invoke(cli, base + ["--leaf-size", "0"]))


def test_graph_missing_file(tmp_path):
    msg = _one_line_error(CliRunner().invoke(cli, ["graph", str(tmp_path / "nope.csv")]))
    assert "does not exist" in msg
