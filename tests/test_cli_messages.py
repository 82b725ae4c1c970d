"""Silent defaults said aloud: the radius chosen for the user, rule 4's bridge edges."""

import json

import numpy as np
from click.testing import CliRunner

import fmnbench as fb
from fmnbench.cli.main import cli


def _points(n, seed):
    return np.random.default_rng(np.random.SeedSequence(seed)).uniform(-1, 1, (n, 2))


def _graph(tmp_path, n, seed, *args):
    res = CliRunner().invoke(cli, ["graph", "--random", str(n), "--seed", str(seed), "--out",
                                   str(tmp_path / "g"), *args])
    assert res.exit_code == 0, res.output
    summary = [ln for ln in res.output.splitlines() if "nodes," in ln][-1]
    return summary, json.loads((tmp_path / "g" / "metrics.json").read_text())


def test_rfmn_default_radius_said_and_disconnection_counted(tmp_path):
    # seed 2, 300 points: the FMN restricted to the RGG's threshold has 2 components
    pts = _points(300, 2)
    r = fb.connectivity_threshold(pts)
    k = fb.n_components(fb.restrict(fb.fmn(pts), r))
    assert k == 2
    summary, metrics = _graph(tmp_path, 300, 2, "--family", "rfmn")
    assert metrics["r"] == r and metrics["components"] == k
    assert f"{k} component(s) (r = {r:.6g}: the RGG's connectivity threshold, --r not given)" \
        in summary
    assert (f"--r not given: r = {r:.6g}, the RGG's connectivity threshold (the smallest r "
            f"that connects RGG(r)); RFMN({r:g}) is then disconnected: {k} components") \
        in metrics["notes"]


def test_rfmn_default_radius_connected_case(tmp_path):
    summary, metrics = _graph(tmp_path, 300, 0, "--family", "rfmn")
    assert metrics["components"] == 1
    assert any(n.endswith("is then connected") for n in metrics["notes"]), metrics["notes"]


def test_given_radius_is_not_called_a_default(tmp_path):
    summary, metrics = _graph(tmp_path, 300, 0, "--family", "rfmn", "--r", "0.2")
    assert "--r not given" not in summary
    assert not any("--r not given" in n for n in metrics["notes"])


def test_colleague_bridges_are_counted(tmp_path):
    g = fb.fmn(_points(200, 1), adjacency="colleague")
    paper, bridges = g.meta["components_paper"], g.meta["n_bridge_edges"]
    assert paper == 4 and bridges == 3  # Kruskal over the components: K - 1 bridges
    summary, metrics = _graph(tmp_path, 200, 1, "--adjacency", "colleague")
    assert metrics["components"] == 1 and metrics["components_paper"] == paper
    assert "1 component(s) (the paper's rules leave 4; 3 bridge edges added)" in summary
    assert ("the paper's rules leave 4 components; 3 bridge edges added to connect them "
            "(--connect paper adds none)") in metrics["notes"]


def test_no_bridge_note_with_paper_rules(tmp_path):
    summary, metrics = _graph(tmp_path, 200, 1, "--adjacency", "colleague", "--connect",
                              "paper")
    assert "bridge edge" not in summary
    assert not any("bridge edge" in n for n in metrics["notes"])
    assert metrics["components"] == metrics["components_paper"] == 4


def test_motion_stable_fmn_in_the_titles(tmp_path):
    from .test_motion import _cfg

    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["motion", "--config", str(_cfg(tmp_path)), "--out", str(out),
                                   "--steps", "3", "--stable", "0.25", "--no-plots",
                                   "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "writing figures" not in res.output  # --no-plots: nothing to announce
    summary = json.loads((out / "summary.json").read_text())
    assert summary["title"].endswith(", stable FMN (h=0.25)")
    res = CliRunner().invoke(cli, ["motion", "--config", str(_cfg(tmp_path)), "--out", str(out),
                                   "--steps", "3", "--no-plots", "--no-progress"])
    assert "stable" not in json.loads((out / "summary.json").read_text())["title"]


def _run_quiet(args, env_value):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "ENABLE_TAICHI_HEADER_PRINT"}
    if env_value is not None:
        env["ENABLE_TAICHI_HEADER_PRINT"] = env_value
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout + proc.stderr


API = ("import numpy as np, fmnbench as fb; "
       "print(fb.fmn(np.random.default_rng(0).uniform(-1, 1, (200, 2))).n_edges)")
# a kernel module imported first, before anything else of fmnbench: the quiet default must
# still come first (fmnbench/__init__ runs core.runtime before any kernel imports taichi)
KERNEL_FIRST = ("import fmnbench.kernels.tree; from fmnbench.core.runtime import ensure_init; "
                "ensure_init(); print('ready')")


def test_taichi_banners_silent_in_cli_and_api(tmp_path):
    cli_args = ["-m", "fmnbench.cli.main", "graph", "--random", "200", "--out",
                str(tmp_path / "g")]
    for args in (cli_args, ["-c", API], ["-c", KERNEL_FIRST]):
        said = _run_quiet(args, None)
        assert "[Taichi]" not in said, said
        assert said.strip()  # the command's own output still comes
    assert "[Taichi]" not in _run_quiet(["-c", API], "0")


def test_taichi_banners_when_the_user_asks():
    said = _run_quiet(["-c", API], "1")
    assert "[Taichi] version" in said and "[Taichi] Starting on arch=" in said


def test_quick_runs_say_so_above_their_figures(tmp_path):
    from fmnbench.core.results import write_provenance
    from fmnbench.plots.style import QUICK_MARK, mark_quick, saved_quick, use_agg

    plt = use_agg()
    quick, full, empty = tmp_path / "q", tmp_path / "f", tmp_path / "e"
    for folder in (quick, full, empty):
        folder.mkdir()
    write_provenance(quick, config={}, quick=True)
    write_provenance(full, config={}, quick=False)
    assert saved_quick(quick) and not saved_quick(full) and not saved_quick(empty)
    for folder, marked in ((quick, True), (full, False), (empty, False)):
        fig, ax = plt.subplots()
        ax.set_title("a figure")
        assert mark_quick(fig, folder) is marked
        assert [t.get_text() for t in fig.texts] == ([QUICK_MARK] if marked else [])
        plt.close(fig)
    assert "quick" in QUICK_MARK
