"""Result files: strict JSON (non-finite values as null with a note) and the user's umask."""

from __future__ import annotations

import json
import math
import os
import stat

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmnbench.core import results as R


def strict_loads(text: str):
    """``json.loads`` that refuses NaN, Infinity and -Infinity, as JavaScript and jq do."""
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_strict_loads_refuses_what_json_dumps_writes_by_default():
    with pytest.raises(ValueError, match="Infinity"):
        strict_loads(json.dumps({"x": math.inf}))


def test_nonfinite_values_become_null_with_a_note(tmp_path):
    data = {"per_run": [{"median_lifetime_FMN": np.inf}, {"median_lifetime_FMN": 3.0},
                        {"median_lifetime_FMN": math.inf}],
            "mean": np.array([1.0, np.nan, -np.inf]), "count": np.int64(4),
            "ok": np.bool_(True), "ratio": np.float32(0.5)}
    path = R.write_json(tmp_path / "s.json", data,
                        {"median_lifetime_": "no link ended in the run"})
    got = strict_loads(path.read_text())
    assert [r["median_lifetime_FMN"] for r in got["per_run"]] == [None, 3.0, None]
    assert got["mean"] == [1.0, None, None]
    assert got["count"] == 4 and got["ok"] is True and got["ratio"] == 0.5
    notes = got["notes"]
    life = [n for n in notes if n.startswith("median_lifetime_FMN:")]
    assert life == ["median_lifetime_FMN: no link ended in the run (infinite), written null "
                    "(2 value(s), at per_run[*].median_lifetime_FMN)"]
    assert any(n.startswith("mean: not a finite number (NaN)") for n in notes)
    # a quantity named with dots is one name; a top-level list's name is its key
    got = R.finite_json({"m": {"life_FMN(h=0.1)": [math.inf]}}, {"life_": "no link ended"})
    assert got["notes"] == ["life_FMN(h=0.1): no link ended (infinite), written null "
                            "(1 value(s), at m.life_FMN(h=0.1)[*])"]
    assert any(n.startswith("mean: not a finite number (-infinite)") for n in notes)
    # the caller's data is not changed
    assert data["per_run"][0]["median_lifetime_FMN"] == math.inf and "notes" not in data


def test_notes_are_appended_to_a_list_or_a_dict_of_counts():
    assert R.finite_json({"x": 1.0, "notes": ["kept"]}) == {"x": 1.0, "notes": ["kept"]}
    got = R.finite_json({"x": math.nan, "notes": ["kept"]})
    assert got["notes"][0] == "kept" and got["notes"][1].startswith("x: ")
    got = R.finite_json({"x": math.nan, "notes": {"3 frames dropped": 3}})
    assert got["notes"]["3 frames dropped"] == 3 and len(got["notes"]) == 2
    with pytest.raises(ValueError, match="'notes'"):
        R.finite_json({"x": math.nan, "notes": "a string"})
    with pytest.raises(ValueError, match="not an object"):
        R.finite_json([math.inf])
    assert R.finite_json([1.0, 2]) == [1.0, 2]


def test_unknown_types_fail_loudly():
    with pytest.raises(TypeError, match="not JSON serialisable"):
        R.json_text({"x": object()})


# no subnormals: once Taichi has run, the process flushes them to 0 when parsing (FTZ/DAZ)
finite_or_not = st.one_of(st.floats(allow_nan=True, allow_infinity=True,
                                    allow_subnormal=False), st.integers(),
                          st.booleans(), st.none(), st.text(max_size=5))
documents = st.recursive(finite_or_not, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.dictionaries(st.text("abc_", max_size=4), kids, max_size=4)),
    max_leaves=20)


@settings(max_examples=60, deadline=None)
@given(st.dictionaries(st.text("xyz", min_size=1, max_size=3), documents, max_size=4))
def test_property_any_document_is_strict_json(doc):
    got = strict_loads(R.json_text(doc))

    def same(a, b):  # finite values survive, non-finite ones are None
        if isinstance(a, float) and not math.isfinite(a):
            return b is None
        if isinstance(a, dict):
            return all(same(v, b[str(k)]) for k, v in a.items())
        if isinstance(a, list):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
        return a == b

    assert same(doc, got)
    n_bad = R.json_text(doc).count("null") - json.dumps(doc).count("null")
    assert (n_bad > 0) == ("notes" in got and got["notes"] != doc.get("notes"))


def test_edgeless_graph_ratios_are_null_with_notes():
    from fmnbench.core.graph import Graph
    from fmnbench.metrics import summary

    s = summary(Graph.from_edges(np.array([[0.0, 0.0], [1.0, 0.0]]), []))
    assert s["efficiency_hop"] == 0.0
    for key in ("efficiency_per_edge_hop", "efficiency_per_edge_euclidean",
                "efficiency_per_energy_uni_hop", "efficiency_per_energy_omni_euclidean"):
        assert s[key] is None
        assert any(n.startswith(f"{key}: ") for n in s["notes"])
    # a graph with edges has no such note
    s = summary(Graph.from_edges(np.array([[0.0, 0.0], [1.0, 0.0]]), [[0, 1]]))
    assert s["efficiency_per_edge_hop"] == 1.0 and "notes" not in s


def test_graph_cli_edgeless_metrics_json(tmp_path):
    from click.testing import CliRunner

    from fmnbench.cli.main import cli

    pts = tmp_path / "p.csv"
    pts.write_text("0,0\n1,0\n0,1\n")
    res = CliRunner().invoke(cli, ["graph", str(pts), "--family", "rgg", "--r", "0.1",
                                   "--out", str(tmp_path / "g")], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    m = strict_loads((tmp_path / "g" / "metrics.json").read_text())
    assert m["edges"] == 0 and m["efficiency_per_edge_hop"] is None
    assert any("efficiency_per_edge_hop: the graph has no edges" in n for n in m["notes"])


@pytest.fixture
def umask():
    """Set the process umask for one test (restored after it)."""
    old = os.umask(0o022)
    os.umask(old)

    def set_(mask):
        os.umask(mask)

    yield set_
    os.umask(old)


@pytest.mark.parametrize(("mask", "file_mode", "dir_mode"),
                         [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700), (0o002, 0o664, 0o775)])
def test_result_files_get_the_umask(tmp_path, umask, mask, file_mode, dir_mode):
    umask(mask)
    assert R.current_umask() == mask
    assert R.file_mode() == file_mode
    d = R.writable_dir(tmp_path / "a" / "b")
    writers = {"t.txt": lambda p: R.write_text(p, "x"),
               "j.json": lambda p: R.write_json(p, {"x": 1}),
               "a.npz": lambda p: R.save_npz(p, x=np.arange(3)),
               "t.csv": lambda p: R.save_table(p, np.eye(2), "a,b")}
    for name, write in writers.items():
        write(d / name)
        assert stat.S_IMODE((d / name).stat().st_mode) == file_mode, name
    for folder in (tmp_path / "a", d):
        assert stat.S_IMODE(folder.stat().st_mode) == dir_mode
    store = R.TrialStore(d, "k")
    store.save(0, x=np.arange(2))
    assert stat.S_IMODE(store.path(0).stat().st_mode) == file_mode
    # no temporary file is left beside the results
    assert sorted(p.name for p in d.iterdir()) == ["a.npz", "j.json", "t.csv", "t.txt",
                                                   "trials"]


def test_motion_with_one_robot_writes_null_distance_with_a_note(tmp_path):
    from click.testing import CliRunner

    from fmnbench.cli.main import cli

    res = CliRunner().invoke(cli, ["motion", "--robots", "1", "--steps", "2", "--no-plots",
                                   "--no-progress", "--out", str(tmp_path)],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    s = strict_loads((tmp_path / "summary.json").read_text())
    assert s["min_robot_distance_over_run"] is None
    assert any(n.startswith("min_robot_distance_over_run: fewer than two robots")
               for n in s["notes"])
