"""The claims read only their own run's data, withhold quick verdicts and refuse thin fits."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli
from fmnbench.core.config import CONFIG_DIR
from fmnbench.experiments import claim_studies as CS
from fmnbench.experiments.claims import QUICK_VERDICT, withhold_verdicts
from fmnbench.experiments.common import saved_or_computed

from .test_results_strict import strict_loads


def test_fit_refused_with_fewer_than_three_sizes_or_a_short_span():
    for ns in ([500, 1000], [1000, 2000, 5000], [1e5]):
        ns = np.array(ns, float)
        c = CS.fmm_scaling(ns, 1e-6 * ns, "s")
        assert c["verdict"] == "not measured: needs >= 3 sizes spanning >= 10x"
        assert "loglog_slope_fmm_time_vs_N" not in c["measured"]
        assert f"{len(ns)} sizes" in c["measured"]["fit_n_range"]
    ns = np.array([1e3, 1e4, 1e5, 1e6])
    c = CS.fmm_scaling(ns, 1e-6 * ns, "s")  # t = a N; two sizes >= 1e5 are too few: all fitted
    assert c["verdict"] == "holds"
    assert c["measured"]["loglog_slope_fmm_time_vs_N"] == pytest.approx(1.0)
    assert c["measured"]["fit_n_range"] == "N = 1000 ... 1e+06 (4 sizes, span 1000x)"
    c = CS.fmm_scaling(ns, 1e-9 * ns ** 1.5, "s")
    assert c["verdict"] == "does not hold"


def test_withhold_verdicts_everywhere():
    report = {"claims": [{"id": "a", "verdict": "holds", "paired": [{"verdict": "tie"}],
                          "sensitivity": {"holds_in": [1]}, "note": "holds at r = 1"}],
              "variants": {"cells": [{"best_hop_per_edge": "does not hold", "trials": 2}]},
              "topology": {"variants": [{"verdict": "holds partly"}]}}
    got = withhold_verdicts(report)
    assert got["claims"][0]["verdict"] == got["claims"][0]["paired"][0]["verdict"] == \
        QUICK_VERDICT
    assert got["claims"][0]["sensitivity"] is None
    assert got["claims"][0]["note"] == "holds at r = 1"  # prose is kept
    assert got["variants"]["cells"][0] == {"best_hop_per_edge": QUICK_VERDICT, "trials": 2}
    assert got["topology"]["variants"][0]["verdict"] == QUICK_VERDICT
    assert report["claims"][0]["verdict"] == "holds"


def test_saved_or_computed_never_reads_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results" / "fig7").mkdir(parents=True)
    (tmp_path / "results" / "fig7" / "summary.json").write_text('{"from": "cwd"}')
    out, src = tmp_path / "run", tmp_path / "src"
    calls = []

    def compute(where):
        calls.append(where)
        where.mkdir(parents=True, exist_ok=True)
        (where / "summary.json").write_text('{"from": "computed"}')

    assert saved_or_computed(None, "fig7", "summary.json", out, compute) == (
        {"from": "computed"}, "fig7/summary.json (computed by this run)")
    assert calls == [out / "fig7"]
    (src / "fig7").mkdir(parents=True)
    (src / "fig7" / "summary.json").write_text('{"from": "sources"}')
    got, where = saved_or_computed(src, "fig7", "summary.json", out, compute)
    assert got == {"from": "sources"} and where == str(src / "fig7" / "summary.json")
    assert len(calls) == 1
    # a sources folder without the study: computed into out
    assert saved_or_computed(tmp_path / "empty", "fig8", "summary.json", out,
                             compute)[0] == {"from": "computed"}


def test_cost_study_ignores_the_current_folder_and_rereads_its_ladder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fake = {"results": [{"n": n, "median_s": {"tree": 1.0, "fmn": 1.0, "fmm": 1.0,
                                              "delaunay": 0.1, "gabriel": 0.1}}
                        for n in (1e3, 1e4, 1e5)]}
    (tmp_path / "results" / "scale").mkdir(parents=True)
    (tmp_path / "results" / "scale" / "scale.json").write_text(json.dumps(fake))
    timed = []

    def ladder(sw, ladder):
        timed.append(list(ladder))
        return [CS._with_fastest({"n": int(n), "tree": 1e-4, "fmn": 1e-4, "fmm": 1e-6 * n,
                                  "delaunay": 1e-3, "gabriel": 2e-3},
                                 {"delaunay": 1e-3, "gabriel": 2e-3}) for n in ladder]

    monkeypatch.setattr(CS, "_ladder", ladder)
    sw = {"eps": 0.5e-3, "seed": 1, "scenario": str(CONFIG_DIR / "scenario.toml")}
    out = tmp_path / "out"
    out.mkdir()
    first = CS.cost_study(sw, [100, 1000, 10000], None, out)
    assert timed == [[100, 1000, 10000]]
    assert first[0]["measured"]["source"] == ("own ladder N = [100, 1000, 10000] "
                                              "(build_cost_ladder.json)")
    assert first[0]["verdict"] == "holds"  # the cwd's scale.json would say "does not hold"
    assert first == CS.cost_study(sw, [100, 1000, 10000], None, out)
    assert len(timed) == 1  # read back, not timed again
    CS.cost_study(sw, [100, 1000], None, out)  # another ladder: timed
    assert len(timed) == 2
    given = CS.cost_study(sw, [], tmp_path / "results" / "scale" / "scale.json", out)
    assert given[0]["verdict"] == "does not hold"  # an explicit scale.json is read
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(ValueError, match="not a readable fmnbench scale summary"):
        CS.cost_study(sw, [], bad, out)


def test_sources_option_checked(tmp_path):
    r = CliRunner().invoke(cli, ["reproduce", "fig1", "--sources", str(tmp_path)])
    assert r.exit_code != 0 and "--sources applies to 'claims' only" in r.output
    r = CliRunner().invoke(cli, ["reproduce", "claims", "--sources", str(tmp_path / "no")])
    assert r.exit_code != 0 and "does not exist" in r.output


def test_missing_claim_sources_lists_what_a_claims_run_computes(tmp_path):
    from fmnbench.experiments.common import CLAIM_SOURCES, missing_claim_sources

    every = [name for name, _ in CLAIM_SOURCES]
    assert missing_claim_sources(None) == every
    assert missing_claim_sources(tmp_path) == every
    (tmp_path / "fig8").mkdir()
    (tmp_path / "fig8" / "summary.json").write_text("{}")
    (tmp_path / "topology").mkdir()
    (tmp_path / "topology" / "summary.json").write_text("{}")  # its npz is missing
    assert missing_claim_sources(tmp_path) == [n for n in every if n != "fig8"]


def _full_folder(root: Path):
    """A current folder full of someone else's results, with numbers unlike this run's."""
    scale = {"results": [{"n": n, "median_s": {"tree": 1e-6 * n, "fmn": 1e-6 * n, "fmm": 1e-3,
                                               "delaunay": 1.0, "gabriel": 1.0}}
                         for n in (1000, 10000, 100000)]}
    (root / "results" / "scale").mkdir(parents=True)
    (root / "results" / "scale" / "scale.json").write_text(json.dumps(scale))
    for name, file in (("fig7", "summary.json"), ("fig8", "summary.json"),
                       ("resilience", "resilience.json"), ("routing", "wide_area.json")):
        (root / "results" / name).mkdir(parents=True)
        (root / "results" / name / file).write_text('{"someone": "else"}')


@pytest.mark.slow
def test_claims_identical_from_an_empty_and_a_full_folder(tmp_path, monkeypatch):
    """Acceptance: ``reproduce claims --quick --out X`` gives the same CLAIMS.md from an empty
    folder and from one full of other results (the second run resumes the first's caches in
    X, which is this run's own data; it never reads the current folder)."""
    out = tmp_path / "X"
    runs = {}
    for name in ("empty", "full"):
        cwd = tmp_path / name
        cwd.mkdir()
        if name == "full":
            _full_folder(cwd)
        monkeypatch.chdir(cwd)
        r = CliRunner().invoke(cli, ["reproduce", "claims", "--quick", "--no-progress",
                                     "--out", str(out)], catch_exceptions=False)
        assert r.exit_code == 0, r.output
        # said before the work: what the claims will compute for want of --sources
        assert ("note: the claims compute what no --sources gives: fig7, fig8, topology, "
                "resilience, routing") in r.output
        runs[name] = (out / "CLAIMS.md").read_bytes()
        assert not (cwd / "results" / "claims").exists()
    assert runs["empty"] == runs["full"]
    text = runs["empty"].decode()
    assert "**Quick run (`--quick`): not a verdict.**" in text
    assert "results/scale" not in text and str(tmp_path) not in text
    report = strict_loads((out / "claims.json").read_text())
    assert {c["verdict"] for c in report["claims"]} <= {
        QUICK_VERDICT, "not measured: needs >= 3 sizes spanning >= 10x"}
    assert "**holds**" not in text and "**does not hold**" not in text


@pytest.mark.slow
def test_reproduce_all_quick_strict_json_and_0644(tmp_path, monkeypatch):
    """Acceptance: every JSON file ``reproduce all --quick`` leaves parses strictly, every
    file is 0644 (umask 022) and every folder 0755; the claims read this run's figures."""
    old = os.umask(0o022)
    try:
        monkeypatch.chdir(tmp_path)
        root = tmp_path / "R"
        r = CliRunner().invoke(cli, ["reproduce", "all", "--quick", "--no-progress", "--out",
                                     str(root)], catch_exceptions=False)
        assert r.exit_code == 0, r.output
    finally:
        os.umask(old)
    files = [p for p in root.rglob("*") if p.is_file()]
    assert len(files) > 50
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p
        if p.suffix == ".json":
            strict_loads(p.read_text())
    for p in root.rglob("*"):
        if p.is_dir():
            assert stat.S_IMODE(p.stat().st_mode) == 0o755, p
    fig7 = json.loads((root / "fig7" / "summary.json").read_text())
    if any(v is None for v in fig7["mean_over_runs"].values()):
        assert any(n.startswith("median_lifetime_") for n in fig7["notes"])
    claims = (root / "claims" / "CLAIMS.md").read_text()
    assert str(root / "fig7" / "summary.json") in claims  # this run's fig7, not recomputed
    assert not (root / "claims" / "fig7").exists()
