"""``fmnbench resilience``: a small run end to end, resumed from its cache, reproducible, and
one-line errors for bad input; the claims built from its summary."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli
from fmnbench.experiments.claims_resilience import resilience_claims

SMALL = ["resilience", "--quick", "--robots", "80", "--domain-size", "15", "--families",
         "FMN,D,G", "--no-progress"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("res")
    res = CliRunner().invoke(cli, SMALL + ["--out", str(out)])
    assert res.exit_code == 0, res.output
    # the drawing phase after the progress bar is announced before it starts
    assert res.output.index("drawing the figures (domains, connected, failures, timing)") \
        < res.output.index(" robots, F = ")
    return out


def test_writes_data_figures_and_provenance(run_dir):
    for name in ("resilience.json", "domains.csv", "plans.csv", "failures.csv", "timing.csv",
                 "resilience.npz", "provenance.json"):
        assert (run_dir / name).is_file(), name
    for fig in ("domains", "connected", "failures", "timing"):
        for ext in ("png", "pdf"):
            assert (run_dir / f"resilience_{fig}.{ext}").is_file()
    assert json.loads((run_dir / "provenance.json").read_text())["quick"] is True
    s = json.loads((run_dir / "resilience.json").read_text())
    assert set(s["families"]) == {"FMN", "D", "G"}
    for row in s["families"].values():
        for model in s["capacity_models"]:
            if model in row:
                assert row[model]["r3_delivered_min"] == pytest.approx(1.0)
                assert row[model]["r3_below_recompute"] == 0


def _numbers(path):
    s = json.loads(path.read_text())
    s.pop("seconds")
    for row in s["families"].values():
        for m in list(row.values()):
            if isinstance(m, dict):
                for k in [k for k in m if "seconds" in k]:
                    m.pop(k)
    s.pop("timing")
    return s


def test_resume_and_same_seed_same_output(run_dir, tmp_path):
    before = (run_dir / "domains.csv").read_text()
    res = CliRunner().invoke(cli, SMALL + ["--out", str(run_dir)])  # all cached: resumes
    assert res.exit_code == 0, res.output
    assert (run_dir / "domains.csv").read_text() == before
    res = CliRunner().invoke(cli, SMALL + ["--out", str(tmp_path)])  # fresh, same seed
    assert res.exit_code == 0, res.output
    assert (tmp_path / "domains.csv").read_text() == before
    assert _numbers(tmp_path / "resilience.json") == _numbers(run_dir / "resilience.json")


def test_claims_from_a_run(run_dir):
    s = json.loads((run_dir / "resilience.json").read_text())
    claims = resilience_claims(s, str(run_dir))
    assert [c["id"] for c in claims] == ["r3_lp_50_nodes", "r3_instant_failover",
                                         "r3_connected_local_subgraphs"]
    assert all(c["verdict"] in ("holds", "holds partly", "does not hold") and c["quote"]
               and c["measured"] for c in claims)


@pytest.mark.parametrize("args, needle", [
    (["--F", "4"], "F must be 1, 2 or 3"),
    (["--F", "0"], "F must be an integer >= 1"),
    (["--families", "FMN,XYZ"], "families must be a comma list"),
    (["--robots", "many"], "--robots"),
    (["--domain-size", "2"], "domain_size must be an integer >= 3"),
    (["--trials", "0"], "trials must be an integer >= 1"),
    (["--seed", "-1"], "--seed must be >= 0"),
])
def test_bad_input_is_one_line_error(args, needle, tmp_path):
    res = CliRunner().invoke(cli, ["resilience", "--quick", "--out", str(tmp_path)] + args)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error:") and needle in lines[0], res.output


def test_out_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    res = CliRunner().invoke(cli, ["resilience", "--quick", "--out", str(f)])
    assert res.exit_code == 2 and "Error:" in res.output, res.output
