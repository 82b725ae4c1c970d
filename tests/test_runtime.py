"""The one ti.init: only the CPU backend is accepted."""

import os

import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli
from fmnbench.core import runtime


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


@pytest.mark.parametrize("env, expect", [("1", "True"), ("0", "False")])
def test_keep_freed_memory_switch(env, expect):
    import platform
    import subprocess
    import sys

    if not sys.platform.startswith("linux") or platform.libc_ver()[0] != "glibc":
        pytest.skip("mallopt thresholds are a glibc feature")
    code = "from fmnbench.core import runtime; print(runtime.keep_freed_memory())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "FMNBENCH_MALLOC_KEEP": env},
                         check=True)
    assert out.stdout.strip() == expect
