"""Point files as the README states them: headers obeyed, comments, quotes, the shipped sample."""

from __future__ import annotations

import importlib.util
import json
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli
from fmnbench.core.io import load_points

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "fmnbench" / "data" / "points.csv"

PTS = np.array([[0.5, -0.25], [1.75, 2.0], [-3.0, 0.125], [2.5, 1.5]])


def _write(tmp_path, text, name="p.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


def _rows(fmt, quote=""):
    return "".join(fmt.format(k=100 + k, x=f"{quote}{x}{quote}", y=f"{quote}{y}{quote}")
                   for k, (x, y) in enumerate(PTS))


@pytest.mark.parametrize("header,fmt", [
    ("id,x,y\n", "{k},{x},{y}\n"),
    ("ID,X,Y\n", "{k},{x},{y}\n"),
    ("id x y\n", "{k} {x} {y}\n"),
    ("id,  x , y\n", "{k}, {x}, {y}\n"),
    ("y,id,x\n", "{y},{k},{x}\n"),
    ("x,y\n", "{x},{y}\n"),
    ("", "{x},{y}\n"),
    ("", "{x}\t{y}\n"),
    ("", "{x} {y} {k}\n"),  # no header: the first two columns are x, y
])
def test_header_names_pick_x_and_y(tmp_path, header, fmt):
    got = load_points(_write(tmp_path, header + _rows(fmt)))
    np.testing.assert_array_equal(got, PTS)


@pytest.mark.parametrize("quote", ['"', "'"])
def test_quoted_fields_parse(tmp_path, quote):
    header = ",".join(f"{quote}{n}{quote}" for n in ("id", "x", "y")) + "\n"
    got = load_points(_write(tmp_path, header + _rows("{k},{x},{y}\n", quote)))
    np.testing.assert_array_equal(got, PTS)
    got = load_points(_write(tmp_path, _rows("{x},{y}\n", quote), "q.csv"))
    np.testing.assert_array_equal(got, PTS)


def test_comments_and_blank_lines_are_skipped(tmp_path):
    rows = _rows("{k},{x},{y}\n").splitlines(keepends=True)
    text = "# robots, metres\n\nid,x,y\n" + rows[0] + "  # a note\n\n" + "".join(rows[1:])
    np.testing.assert_array_equal(load_points(_write(tmp_path, text)), PTS)


def test_header_without_x_y_and_more_columns_is_refused(tmp_path):
    f = _write(tmp_path, "id,east,north\n" + _rows("{k},{x},{y}\n"))
    with pytest.raises(ValueError, match="does not name the column"):
        load_points(f)


def test_quoted_non_number_is_a_clear_error(tmp_path):
    f = _write(tmp_path, 'x,y\n"0.1","abc"\n')
    with pytest.raises(ValueError, match="abc"):
        load_points(f)


def test_sample_file_is_what_its_generator_makes():
    spec = importlib.util.spec_from_file_location("make_point_sample",
                                                  REPO / "bench" / "make_point_sample.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    pts = load_points(SAMPLE)
    np.testing.assert_allclose(pts, mod.sample_points(150, 7), atol=5e-4)
    # independent read of the columns named x and y (numpy, skipping the comment and header)
    table = np.loadtxt(SAMPLE, delimiter=",", comments="#", skiprows=2)
    assert SAMPLE.read_text().splitlines()[1] == "id,x,y"
    np.testing.assert_array_equal(pts, table[:, 1:3])
    assert table[0, 0] == 101 and pts[:, 0].max() < 100  # the ids are not read as x


def test_sample_is_package_data():
    try:
        import tomllib
    except ModuleNotFoundError:  # python 3.10
        import tomli as tomllib

    assert resources.files("fmnbench").joinpath("data", "points.csv").is_file()
    with open(REPO / "pyproject.toml", "rb") as fh:
        setup = tomllib.load(fh)["tool"]["setuptools"]
    assert "data/*.csv" in setup["package-data"]["fmnbench"]


def test_graph_cli_reads_x_and_y_of_an_id_x_y_csv(tmp_path):
    """The acceptance line: ``fmnbench graph`` on a CSV with header id,x,y reads x and y (its
    edge lengths are distances between the x, y columns, not involving the ids)."""
    out = tmp_path / "g"
    res = CliRunner().invoke(cli, ["graph", str(SAMPLE), "--family", "rgg", "--r", "6",
                                   "--out", str(out)])
    assert res.exit_code == 0, res.output
    table = np.loadtxt(SAMPLE, delimiter=",", comments="#", skiprows=2)
    xy = table[:, 1:3]
    edges = np.loadtxt(out / "edges.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2))
    i, j = edges[:, 0].astype(int), edges[:, 1].astype(int)
    np.testing.assert_allclose(edges[:, 2], np.hypot(*(xy[i] - xy[j]).T), rtol=1e-12)
    # brute force RGG(6) on x, y
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    want = {(a, b) for a, b in zip(*np.nonzero(np.triu(d <= 6, 1)))}
    assert set(zip(i.tolist(), j.tolist())) == want
    assert json.loads((out / "metrics.json").read_text())["nodes"] == 150
