"""The points' length scale and graph's note when --r is far from it (brute-force oracles)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import pdist, squareform

from fmnbench.cli.main import cli
from fmnbench.metrics.point_scale import diameter, median_nearest_neighbour, radius_scale_note

SAMPLE = Path(__file__).resolve().parents[1] / "fmnbench" / "data" / "points.csv"


def _brute(p):
    d = squareform(pdist(p))
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1))), float(pdist(p).max())


CASES = {
    "random": np.random.default_rng(0).uniform(-5, 5, (200, 2)),
    "lattice": np.stack(np.meshgrid(np.arange(7.0), np.arange(5.0)), -1).reshape(-1, 2),
    "collinear": np.column_stack([np.linspace(0, 3, 9), np.linspace(1, -2, 9)]),
    "repeated": np.repeat(np.random.default_rng(1).uniform(0, 1, (10, 2)), 3, axis=0),
    "vertical": np.column_stack([np.zeros(6), np.arange(6.0) ** 2]),
    "two": np.array([[0.0, 0.0], [3.0, 4.0]]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_scale_matches_brute_force(name):
    p = CASES[name]
    nn, diam = _brute(p)
    assert median_nearest_neighbour(p) == pytest.approx(nn, rel=1e-12, abs=1e-15)
    assert diameter(p) == pytest.approx(diam, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4)), min_size=2, max_size=30))
def test_scale_on_small_integer_sets(pts):
    # integer points: ties, duplicates and collinear sets are common
    p = np.array(pts, float)
    nn, diam = _brute(p)
    assert median_nearest_neighbour(p) == pytest.approx(nn, abs=1e-12)
    assert diameter(p) == pytest.approx(diam, abs=1e-12)


def test_note_only_when_r_is_far_from_the_scale():
    p = CASES["lattice"]  # nearest neighbour 1, diameter sqrt(52)
    assert radius_scale_note(p, 1.0, 58) is None
    assert radius_scale_note(p, 7.2, 595) is None
    low = radius_scale_note(p, 0.5, 0)
    assert "below the median nearest-neighbour distance 1 " in low and "0 edge(s)" in low
    high = radius_scale_note(p, 8.0, 595)
    assert f"above the diameter {np.sqrt(52):.4g}" in high and "coordinate units" in high


def test_graph_cli_notes_a_radius_below_the_points_scale(tmp_path):
    out = tmp_path / "g"
    res = CliRunner().invoke(cli, ["graph", str(SAMPLE), "--family", "rgg", "--r", "0.14",
                                   "--out", str(out)])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    (note,) = [n for n in metrics["notes"] if "nearest-neighbour" in n]
    assert note.startswith("r = 0.14 is below the median nearest-neighbour distance 1.316")
    assert f"the graph has {metrics['edges']} edge(s)" in note
    assert "note: " + note in res.output


def test_graph_cli_notes_a_radius_above_the_diameter_and_not_between(tmp_path):
    base = ["graph", str(SAMPLE), "--family", "rg", "--out", str(tmp_path)]
    res = CliRunner().invoke(cli, base + ["--r", "1000"])
    assert res.exit_code == 0, res.output
    notes = json.loads((tmp_path / "metrics.json").read_text())["notes"]
    assert any("above the diameter" in n for n in notes)
    res = CliRunner().invoke(cli, base + ["--r", "6"])
    assert res.exit_code == 0, res.output
    notes = json.loads((tmp_path / "metrics.json").read_text())["notes"]
    assert not any("diameter" in n or "nearest-neighbour" in n for n in notes)


def test_graph_help_says_the_units_of_r_and_the_file_format():
    text = " ".join(CliRunner().invoke(cli, ["graph", "--help"]).output.split())
    assert "in the point file's coordinate units" in text
    assert "a header naming x and y picks those columns (id,x,y)" in text
