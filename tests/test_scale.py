"""fmnbench scale: ladder parsing, a tiny end-to-end run, slopes, the click command."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.experiments import scale as S


def test_parse_n():
    assert S.parse_n("1e5") == [1000, 3000, 10000, 30000, 100000]
    assert S.parse_n("1e4") == [1000, 3000, 10000]
    assert S.parse_n("5000") == [1000, 3000, 5000]
    assert S.parse_n("500") == [500]
    assert S.parse_n("2000, 1000") == [1000, 2000]
    for bad in ("abc", "0", "-5", ","):
        with pytest.raises(ValueError, match="n must"):
            S.parse_n(bad)


def test_fit_slopes():
    per_n = [{"n": n, "median_s": {"fmm": 1e-6 * n, "direct": 1e-9 * n * n}} for n in
             (1000, 10000, 100000)]
    sl = S.fit_slopes(per_n)
    assert sl["fmm"] == pytest.approx(1.0) and sl["direct"] == pytest.approx(2.0)


@pytest.mark.parametrize("dist", ["uniform", "clusters", "scenario"])
def test_run_small(tmp_path, dist):
    cfg = S.load_scale_config(n="300,600", distribution=dist, repeats=1)
    cfg["pyfmmlib"] = False
    summary = S.run(cfg, tmp_path, progress=False)
    assert summary["ns"] == [300, 600]
    for rec in summary["results"]:
        for k in ("tree", "fmm", "fmn", "delaunay", "gabriel", "rgg", "direct"):
            assert rec["median_s"][k] >= 0
        assert rec["fmm_rel_err"]["gradient"] < cfg["eps"]
        assert rec["peak_rss_gb"] > 0
    assert (tmp_path / "scale.csv").exists()
    data = json.loads((tmp_path / "scale.json").read_text())
    assert "provenance" in data and data["slopes"]
    assert set(summary["compile_s"]) >= {"tree", "fmm", "fmn"}


def test_bad_config_values(tmp_path):
    with pytest.raises(ValueError):
        S.load_scale_config(n="oops")
    with pytest.raises(ValueError, match="distribution"):
        S.load_scale_config(distribution="gaussian")
    with pytest.raises(ValueError, match="eps"):
        S.load_scale_config(eps=2.0)


def test_cli(tmp_path):
    from fmnbench.cli.scale import scale

    out = tmp_path / "sc"
    res = CliRunner().invoke(scale, ["--n", "400", "--repeats", "1", "--out", str(out),
                                     "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "slopes" in res.output or "N=400" in res.output
    for f in ("scale.csv", "scale.json", "scale.png", "scale.pdf"):
        assert (out / f).exists()
    rows = (out / "scale.csv").read_text().splitlines()
    assert rows[0].startswith("n,stage,median_s")
    assert np.isfinite(json.loads((out / "scale.json").read_text())["results"][0]["peak_rss_gb"])


def test_cold_and_warm_reported_apart(tmp_path):
    cfg = S.load_scale_config(n="300", distribution="uniform", repeats=3)
    cfg["pyfmmlib"] = False
    summary = S.run(cfg, tmp_path, progress=False)
    assert summary["warm_up_n"] == S.WARM_UP_N
    for k in ("tree", "fmm", "fmn"):
        cold, warm = summary["cold_s"][k], summary["warm_up_warm_s"][k]
        assert cold > 0 and warm > 0
        assert summary["compile_s"][k] == pytest.approx(max(0.0, cold - warm))
    rec = summary["results"][0]
    assert rec["warm_s"]["fmm"] is not None and rec["first_s"]["fmm"] > 0
    rows = (tmp_path / "scale.csv").read_text().splitlines()
    assert "first_s" in rows[0] and "warm_s" in rows[0]
    single = S.run(dict(cfg, repeats=1), tmp_path / "one", progress=False)
    assert single["results"][0]["warm_s"]["fmm"] is None
