"""Help texts name every figure of the registry; ``--scenario uniform`` is the variants table's
``uniform`` cell and is accepted wherever that reading exists."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli
from fmnbench.registry import FIGURES


def _help(*args):
    res = CliRunner().invoke(cli, [*args, "--help"])
    assert res.exit_code == 0, res.output
    return res.output


@pytest.mark.parametrize("args", [(), ("reproduce",)], ids=["top", "reproduce"])
def test_help_names_every_registry_figure(args):
    text = _help(*args)
    for name in FIGURES:
        assert re.search(rf"\b{re.escape(name)}\b", text), (name, text)
    assert "fig1 ... fig6" not in text


def test_reproduce_help_describes_each_figure():
    text = " ".join(_help("reproduce").split())
    for name, entry in FIGURES.items():
        assert f"{name} {' '.join(entry.description.split())}" in text


def test_cli_imports_the_registry_only_for_help():
    code = ("import sys, fmnbench.cli.main as m; a = 'fmnbench.registry' in sys.modules; "
            "m.cli.get_command(None, 'reproduce').help; print(a, 'fmnbench.registry' in "
            "sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True"]


def test_uniform_is_the_toy_scenario_without_charges_in_the_tree():
    from fmnbench.core.config import CONFIG_DIR
    from fmnbench.experiments.common import load_instance_config
    from fmnbench.experiments.sweep import load_sweep_config
    from fmnbench.motion.scenario import scenario_choice, scenario_path

    toy = scenario_path("toy")
    assert scenario_choice("uniform") == (toy, {"ambient_in_tree": False})
    assert scenario_choice("dense") == (scenario_path("dense"), {})
    for name in ("fig1", "fig3"):
        cfg = load_instance_config(CONFIG_DIR / f"{name}.toml", scenario="uniform")
        assert cfg["ambient_in_tree"] is False and cfg["scenario"] == str(toy)
        assert load_instance_config(CONFIG_DIR / f"{name}.toml")["ambient_in_tree"] is True
    sw = load_sweep_config(CONFIG_DIR / "fig5.toml", scenario="uniform")["sweep"]
    assert sw["ambient_in_tree"] is False and sw["scenario"] == str(toy)
    assert load_sweep_config(CONFIG_DIR / "fig5.toml", scenario="dense")["sweep"][
        "ambient_in_tree"] is True


def test_variants_table_scenarios_are_what_the_cli_accepts():
    from fmnbench.core.config import CONFIG_DIR
    from fmnbench.experiments.sweep import load_sweep_config
    from fmnbench.experiments.variants import SCHEMA, cells
    from fmnbench.motion.scenario import scenario_choice

    sw = load_sweep_config(CONFIG_DIR / "fig5.toml")["sweep"]
    names = SCHEMA["scenarios"].choices
    cfg = {"scenarios": list(names), "adjacency": [], "leaf_sizes": [], "cliques": []}
    for cell in cells(cfg, sw)[1:]:
        path, keys = scenario_choice(cell["value"])  # every value is a --scenario
        want = dict(keys) if keys else {"scenario": str(path)}
        assert cell["overrides"] == want, cell
    for name in names:
        assert re.search(rf"\b{name}\b", _help("reproduce")), name


@pytest.mark.parametrize("figure,match", [
    ("fig7", "applies to fig1, fig2, fig3, fig4, fig5, fig6 only"),
    ("claims", "not to 'claims'"),
])
def test_uniform_refused_with_one_line_where_it_does_not_apply(tmp_path, figure, match):
    res = CliRunner().invoke(cli, ["reproduce", figure, "--scenario", "uniform", "--out",
                                   str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    assert match in res.output.strip().splitlines()[-1] and "Traceback" not in res.output
    assert not (tmp_path / "o").exists()


def test_unknown_scenario_lists_the_names():
    res = CliRunner().invoke(cli, ["reproduce", "fig1", "--scenario", "nowhere"])
    assert res.exit_code == 2
    assert "toy, dense, uniform" in res.output
