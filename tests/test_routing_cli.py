"""``fmnbench routing``: a small run end to end, resumed from its cache to the same numbers,
the design's guarantees in its summary, and one-line errors for bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli

SMALL = ["routing", "--quick", "--robots", "60", "--domain-size", "15", "--families",
         "FMN,RGG", "--pairs", "40", "--no-progress"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("routing")
    res = CliRunner().invoke(cli, SMALL + ["--out", str(out)])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_writes_data_figures_and_provenance(run_dir):
    out, text = run_dir
    for name in ("wide_area.json", "wide_area.csv", "wide_area.npz", "provenance.json"):
        assert (out / name).is_file(), name
    for fig in ("delivery", "stretch", "state"):
        for ext in ("png", "pdf"):
            assert (out / f"wide_area_{fig}.{ext}").is_file()
    assert json.loads((out / "provenance.json").read_text())["quick"] is True
    assert "FMN F1: delivered" in text
    assert text.index("drawing the figures (delivery, stretch, state)") \
        < text.index("FMN F1: delivered")


def test_summary_keeps_the_guarantees(run_dir):
    out, _ = run_dir
    s = json.loads((out / "wide_area.json").read_text())
    assert set(s["families"]) == {"FMN", "RGG"}
    for per_f in s["families"].values():
        r = per_f["F1"][0]
        assert r["delivered_no_failure"] == 1.0
        # failures are drawn only in protected domains and on pairs with >= F+1 links
        assert r["delivered_min_after_failures"] == 1.0
        assert r["state_bound_ok"]
        assert r["hop_stretch_mean"] >= 1.0
    # GPSR delivers every pair of the static connected range-limited graph
    assert s["families"]["RGG"]["F1"][0]["gpsr_delivered"][0] == 1.0


def test_resume_gives_the_same_arrays(run_dir, tmp_path):
    out, _ = run_dir
    before = dict(np.load(out / "wide_area.npz"))
    res = CliRunner().invoke(cli, SMALL + ["--out", str(out)])
    assert res.exit_code == 0, res.output
    after = dict(np.load(out / "wide_area.npz"))
    assert before.keys() == after.keys()
    for k in before:
        if not k.endswith(("_s", "_s_median", "_local_all", "_info")):
            np.testing.assert_array_equal(before[k], after[k], err_msg=k)  # NaN == NaN here


@pytest.mark.parametrize("args, msg", [
    (["--F", "4"], "F must list values in 1..3"),
    (["--families", "FMN,XYZ"], "families must be a comma list"),
    (["--pairs", "0"], "pairs must be an integer >= 1"),
    (["--workers", "-1"], "workers must be an integer >= 0"),
])
def test_bad_input_is_one_line(args, msg, tmp_path):
    res = CliRunner().invoke(cli, ["routing", "--quick", "--out", str(tmp_path)] + args)
    assert res.exit_code != 0
    assert msg in res.output
    assert "Traceback" not in res.output


def _row(delivered, gpsr, mlu, flat):
    return {"delivered": delivered, "gpsr_delivered": gpsr, "mlu": mlu, "mlu_flat": flat}


def test_wide_area_claim_grades_integrity_and_mlu():
    from fmnbench.experiments.claims_wide_area import wide_area_claims

    base = {"robots": 10, "pairs": 5, "F": [1], "domain_size": 5, "snapshots": {}}
    good = dict(base, families={"FMN": {"F1": [_row([1, 1, 1, 1], [1, .5, .6, .7],
                                                     [1, 1.2, 1.1, 1.3], [1, 1, 1, 1])]}})
    c = wide_area_claims(good)[0]
    assert c["verdict"] == "holds"
    assert c["paired"][0]["verdict"] == "holds"  # beats GPSR on every set
    lossy = dict(base, families={"FMN": {"F1": [_row([1, 1, .9, 1], [1, 1, 1, 1],
                                                      [1, 1.2, 1.1, 1.3], [1, 1, 1, 1])]}})
    assert wide_area_claims(lossy)[0]["verdict"] == "holds partly"
    hot = dict(base, families={"FMN": {"F1": [_row([1, .8, .9, .7], [1, 1, 1, 1],
                                                    [1, 3, 4, 5], [1, 1, 1, 1])]}})
    assert wide_area_claims(hot)[0]["verdict"] == "does not hold"


@pytest.mark.slow
def test_worker_processes_give_the_serial_arrays(tmp_path):
    from fmnbench.experiments.wide_area_study import load_wide_area_config, run

    got = {}
    for w in (1, 2):
        cfg = load_wide_area_config(None, True, robots=40, families="FMN", pairs=20,
                                    snapshots="", workers=w)
        run(tmp_path / str(w), cfg=cfg, progress=False)
        got[w] = dict(np.load(tmp_path / str(w) / "wide_area.npz"))
    assert got[1].keys() == got[2].keys()
    for k in got[1]:
        if not k.endswith(("_s", "_s_median", "_local_all", "_info")):
            np.testing.assert_array_equal(got[1][k], got[2][k], err_msg=k)


def test_publish_copies_the_routing_figures(run_dir, tmp_path):
    from fmnbench.publish import copy_figures

    out, _ = run_dir
    root = tmp_path / "results"
    root.mkdir()
    (root / "routing").symlink_to(out, target_is_directory=True)
    paths = copy_figures(root, tmp_path / "paper_figures")
    names = sorted(p.rsplit("/", 1)[-1] for p in paths)
    assert names == [f"wide_area_{f}.{e}" for f in ("delivery", "state", "stretch")
                     for e in ("pdf", "png")]
