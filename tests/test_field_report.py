"""The field's measures in ``fmnbench graph``'s metrics.json, and energies beyond the f64
range reported as null with their log10 (points at 1e160 and 1e-170), never NaN or inf."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import fmnbench as fb
from fmnbench.cli.main import cli
from fmnbench.metrics.field_report import energy_range_notes, field_summary


def _strict_json(path):
    def refuse(name):
        raise AssertionError(f"{path} holds {name}")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.mark.parametrize("scale, family", [(1e160, "rgg"), (1e160, "fmn"), (1e-170, "gabriel")])
def test_graph_cli_at_extreme_scales(tmp_path, scale, family):
    pts = np.random.default_rng(0).uniform(-1, 1, (120, 2))
    np.savetxt(tmp_path / "unit.csv", pts, delimiter=",")
    np.savetxt(tmp_path / "big.csv", pts * scale, delimiter=",")
    runs = {}
    for name in ("unit", "big"):
        out = tmp_path / name
        res = CliRunner().invoke(cli, ["graph", str(tmp_path / f"{name}.csv"), "--family",
                                       family, "--out", str(out)])
        assert res.exit_code == 0, res.output
        runs[name] = _strict_json(out / "metrics.json")
    unit, big = runs["unit"], runs["big"]
    assert big["edges"] == unit["edges"]
    shift = 2 * math.log10(scale)
    for e in ("uni", "omni"):
        assert big[f"energy_{e}"] is None  # 1e320 or 1e-340: no float64 holds it
        assert big[f"energy_{e}_log10"] == pytest.approx(math.log10(unit[f"energy_{e}"]) + shift)
        assert big[f"efficiency_per_energy_{e}_hop_log10"] == pytest.approx(
            math.log10(unit[f"efficiency_per_energy_{e}_hop"]) - shift)
    assert big["field"]["power_cost"] is None
    assert big["field"]["power_cost_log10"] == pytest.approx(unit["energy_omni_log10"] + shift)
    for key in ("physical_degree", "interference_sender", "interference_receiver", "crossings"):
        assert big["field"][key] == unit["field"][key]
    assert any("outside the float64 range" in note for note in big["notes"])
    assert not any("float64 range" in note for note in unit["notes"])


def test_field_summary_contents():
    pts = np.random.default_rng(1).uniform(0, 1, (80, 2))
    g = fb.restrict(fb.gabriel(pts), 0.3)
    s = field_summary(g, reference=0.3)
    pd = fb.physical_degree(g)
    assert s["physical_degree"] == {"max": int(pd.max()), "mean": float(pd.mean())}
    assert s["power_cost"] == pytest.approx(fb.energy_omni(g))
    assert s["crossings"] == 0
    assert s["stretch"]["length"]["max_connected"] == fb.stretch(g)["max_connected"]
    assert "stretch" not in field_summary(g)
    summary = fb.summary(g)
    assert energy_range_notes(summary, g) == []
    assert summary["energy_uni_log10"] == pytest.approx(math.log10(fb.energy_uni(g)))
