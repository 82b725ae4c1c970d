"""Hostile input at the command line: every bad option, size, file or folder is one line
``Error: ...`` with exit code 2, checked before any work; the trial cache survives damage and
concurrent identical runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli


def one_line_error(args, needle=None):
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: "), res.output
    if needle is not None:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("args, needle", [
    (["scale", "--n", "inf"], "finite"),
    (["scale", "--n", "1e400"], "finite"),
    (["scale", "--n", "1e12"], "at most"),
    (["scale", "--n", "1e9"], "memory"),
    (["scale", "--n", "abc"], "whole number"),
    (["scale", "--eps", "2"], "command line"),
    (["--threads", "100000", "graph", "--random", "10"], "CPU count"),
    (["--threads", "0", "graph", "--random", "10"], "CPU count"),
    (["graph", "--random", "1e9"], "memory"),
    (["graph", "--random", "-5"], ">= 0"),
    (["graph", "--random", "2.5"], "whole number"),
    (["motion", "--robots", "1000000000"], "memory"),
    (["graph", "--random", "50", "--family", "fmn", "--r", "-1"], "has no radius"),
    (["graph", "--random", "50", "--family", "rgg", "--r", "nan"], "finite"),
    (["graph", "--random", "50", "--plot", "x.jpg"], ".png"),
    (["graph", "--random", "50", "--seed", "-1"], "--seed"),
    (["reproduce", "fig1", "--seed", "-1", "--quick"], "--seed"),
    (["reproduce", "fig9"], "unknown figure"),
])
def test_bad_options_are_one_line_errors(args, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one_line_error(args, needle)
    assert not (tmp_path / "results").exists() or not any((tmp_path / "results").rglob("*.*"))


def test_graph_random_accepts_e_notation(tmp_path):
    res = CliRunner().invoke(cli, ["graph", "--random", "1e2", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "metrics.json").read_text())["nodes"] == 100


@pytest.mark.parametrize("command", [
    ["graph", "--random", "50"],
    ["reproduce", "fig1", "--quick", "--no-progress"],
    ["motion", "--robots", "20", "--steps", "2", "--no-progress", "--no-plots"],
    ["scale", "--n", "300", "--repeats", "1", "--no-progress"],
])
@pytest.mark.parametrize("where", ["under_a_file", "read_only"])
def test_unwritable_out_fails_before_work(tmp_path, command, where):
    if where == "under_a_file":
        (tmp_path / "f").write_text("x")
        out = tmp_path / "f" / "out"
    else:
        if os.geteuid() == 0:
            # root writes anywhere; /proc refuses new folders to everyone
            out = Path("/proc/fmnbench-out")
        else:  # pragma: no cover - depends on the user
            ro = tmp_path / "ro"
            ro.mkdir()
            ro.chmod(0o500)
            out = ro / "out"
    msg = one_line_error(command + ["--out", str(out)], "--out")
    assert "cannot write" in msg


def test_plot_under_a_file_fails_before_edges_are_written(tmp_path):
    (tmp_path / "f").write_text("x")
    one_line_error(["graph", "--random", "30", "--out", str(tmp_path / "o"),
                    "--plot", str(tmp_path / "f" / "g.png")], "--plot")
    assert not (tmp_path / "o" / "edges.csv").exists()


@pytest.mark.parametrize("content, needle", [
    ("", "no points"), ("x,y\n", "no points"), (b"\x00\x01\x02\xff\xfe" * 20, None),
])
def test_empty_header_only_and_binary_point_files(tmp_path, content, needle):
    f = tmp_path / "p.csv"
    (f.write_bytes if isinstance(content, bytes) else f.write_text)(content)
    one_line_error(["graph", str(f), "--out", str(tmp_path / "o")], needle)


def test_fake_npy_is_one_line_error(tmp_path):
    f = tmp_path / "p.npy"
    f.write_bytes(b"not an npy file at all")
    msg = one_line_error(["graph", str(f), "--out", str(tmp_path / "o")])
    assert "unsafely" not in msg and "p.npy" in msg


def test_coincident_points_say_why_euclidean_efficiency_is_missing(tmp_path):
    f = tmp_path / "p.csv"
    pts = np.random.default_rng(1).uniform(-1, 1, (40, 2))
    pts[7] = pts[3]
    np.savetxt(f, pts, delimiter=",")
    res = CliRunner().invoke(cli, ["graph", str(f), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["efficiency_euclidean"] is None
    assert m["notes"] and "coincident" in m["notes"][0]
    assert "coincident" in res.output


SMALL = """
[sweep]
trials = 3
n_points = 60
r_min = 0.2
r_max = 0.9
r_count = 3
[plot]
band = "sd"
"""


def _data(folder: Path) -> dict:
    with np.load(folder / "sweep.npz") as z:
        arrays = {k: z[k] for k in z.files if not k.startswith("time_")}
    return {"arrays": arrays, "csv": (folder / "fig5_summary.csv").read_text()}


def test_truncated_trial_is_recomputed_with_a_warning(tmp_path):
    from fmnbench.experiments import fig5

    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    fig5.run(tmp_path / "a", config=cfg, progress=False)
    want = _data(tmp_path / "a")
    trial = next((tmp_path / "a" / "cache").glob("sweep_*/trials/trial_00001.npz"))
    trial.write_bytes(trial.read_bytes()[: trial.stat().st_size // 2])
    with pytest.warns(RuntimeWarning, match="damaged"):
        fig5.run(tmp_path / "a", config=cfg, progress=False)
    got = _data(tmp_path / "a")
    assert got["csv"] == want["csv"]
    for k, v in want["arrays"].items():
        assert np.array_equal(got["arrays"][k], v), k


@pytest.mark.slow
def test_four_concurrent_identical_runs_agree_with_a_single_run(tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    cmd = [sys.executable, "-m", "fmnbench.cli.main", "reproduce", "fig5", "--config", str(cfg),
           "--no-progress"]
    env = dict(os.environ, FMNBENCH_THREADS="1")
    procs = [subprocess.Popen(cmd + ["--out", str(tmp_path / "shared")], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for _ in range(4)]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert [p.returncode for p in procs] == [0] * 4, outs
    single = subprocess.run(cmd + ["--out", str(tmp_path / "single")], env=env,
                            capture_output=True, text=True, timeout=300)
    assert single.returncode == 0, single.stdout + single.stderr
    a, b = _data(tmp_path / "shared"), _data(tmp_path / "single")
    assert a["csv"] == b["csv"]
    for k, v in b["arrays"].items():
        assert np.array_equal(a["arrays"][k], v), k
    assert not list((tmp_path / "shared").rglob("*.tmp*"))  # no temporary file left behind
    for name in ("fig5.png", "fig5.pdf"):
        assert (tmp_path / "shared" / name).read_bytes() == (tmp_path / "single" / name
                                                              ).read_bytes()
