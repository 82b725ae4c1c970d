"""The one ti.init: only the CPU backend is accepted."""

import pytest
from click.testing import CliRunner

from fmnbench import runtime
from fmnbench.cli.main import cli


@pytest.mark.parametrize("arch", ["cuda", "vulkan", "gpu", "metal"])
def test_configure_refuses_other_backends(arch):
    before = runtime.settings()
    with pytest.raises(ValueError, match="only the CPU backend is supported: the kernels rely"):
        runtime.configure(arch=arch)
    assert runtime.settings() == before


def test_configure_cpu():
    runtime.configure(arch="cpu", threads=runtime.settings()["threads"])
    assert runtime.settings()["arch"] == "cpu"


def test_cli_arch_is_cpu_only():
    res = CliRunner().invoke(cli, ["--arch", "cuda", "graph", "--help"])
    assert res.exit_code == 2 and "'cuda' is not" in res.output and "cpu" in res.output
    res = CliRunner().invoke(cli, ["--arch", "cpu", "graph", "--help"])
    assert res.exit_code == 0, res.output
    assert "only cpu" in CliRunner().invoke(cli, ["--help"]).output
