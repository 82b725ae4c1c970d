"""Packaging: the shipped configs/ travel with an installed fmnbench.

The fast tests check the config lookup of the fmnbench under test and the package list in
pyproject.toml; the slow one builds a wheel, installs it into a fresh virtual environment and
runs the main job there, away from the source tree.
"""

from __future__ import annotations

import importlib.resources
import importlib.util
import json
import os
import shutil
import site
import subprocess
import sys
import venv
from importlib import metadata
from pathlib import Path

import pytest

import fmnbench
from fmnbench.core import config

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.name for p in (REPO / "configs").glob("*.toml"))
#: What a wheel is built from (copied, so no build/ or egg-info lands in the source tree).
SOURCES = ("pyproject.toml", "README.md", "MANIFEST.in", "LICENSE", "fmnbench", "configs")


def test_repo_ships_configs():
    assert "fig1.toml" in SHIPPED and "fig5.toml" in SHIPPED


def test_config_dir_holds_every_shipped_config():
    assert isinstance(config.CONFIG_DIR, Path)
    assert sorted(p.name for p in config.CONFIG_DIR.glob("*.toml")) == SHIPPED
    assert config.resolve("fig1.toml") == config.CONFIG_DIR / "fig1.toml"
    assert config.resolve("fig1.toml").is_file()


def test_configs_resource_or_checkout():
    """Installed, ``importlib.resources.files("fmnbench.configs")`` lists every shipped config
    and is CONFIG_DIR; from a checkout (editable install: setuptools' editable finder does not
    import that namespace package; or the source tree on PYTHONPATH), CONFIG_DIR is configs/
    next to the imported package."""
    if importlib.util.find_spec("fmnbench.configs") is None:
        root = Path(fmnbench.__file__).resolve().parents[1]
        assert config.CONFIG_DIR == root / "configs"
        return
    found = importlib.resources.files("fmnbench.configs")
    names = sorted(p.name for p in found.iterdir() if p.name.endswith(".toml"))
    assert names == SHIPPED
    assert (config.CONFIG_DIR / "fig1.toml").read_bytes() == found.joinpath(
        "fig1.toml").read_bytes()


def test_pyproject_lists_every_package():
    """pyproject.toml lists the packages by hand (a package-dir mapping for fmnbench.configs
    cannot be combined with packages.find): every fmnbench/ folder with an __init__.py, and
    fmnbench.configs mapped to configs/ with its TOML files as package data."""
    setup = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {".".join(p.parent.relative_to(REPO).parts)
             for p in (REPO / "fmnbench").rglob("__init__.py")}
    assert set(setup["packages"]) == found | {"fmnbench.configs"}
    assert setup["package-dir"] == {"fmnbench.configs": "configs"}
    assert setup["package-data"]["fmnbench.configs"] == ["*.toml"]


def _clean_env() -> dict:
    """The environment without what would put the source tree or another Python on the path."""
    env = dict(os.environ)
    for name in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PYTHONUSERBASE"):
        env.pop(name, None)
    env["PYTHONNOUSERSITE"] = "1"
    return env


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                          env=_clean_env(), timeout=600, **kw)
    assert proc.returncode == 0, (
        f"{' '.join(map(str, cmd))} exited with {proc.returncode}\n"
        f"--- stdout\n{proc.stdout[-4000:]}\n--- stderr\n{proc.stderr[-4000:]}")
    return proc


def _can_build_without_isolation() -> bool:
    """Whether this environment has what ``[build-system]`` asks for (setuptools >= 68 that
    can make wheels), so pip need not fetch build requirements from an index."""
    try:
        version = tuple(int(x) for x in metadata.version("setuptools").split(".")[:2])
    except (metadata.PackageNotFoundError, ValueError):
        return False
    if version < (68, 0):
        return False
    return version >= (70, 1) or importlib.util.find_spec("wheel") is not None


def _build_wheel(tmp: Path) -> Path:
    src = tmp / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "taichi_kernel_*")
    for name in SOURCES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=ignore)
        elif path.is_file():
            shutil.copy2(path, src / name)
    dist = tmp / "dist"
    cmd = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", dist, src]
    # Else pip fetches the build requirements from the configured index into an isolated
    # build environment (a few seconds more).
    if _can_build_without_isolation():
        cmd.insert(4, "--no-build-isolation")
    _run(cmd, cwd=tmp)
    (wheel,) = dist.glob("fmnbench-*.whl")
    return wheel


def _new_venv(where: Path) -> tuple[Path, Path]:
    """A virtual environment without pip; returns its python and its scripts folder. Its own
    site-packages comes first on sys.path; a .pth file appended afterwards (see the test) makes
    the dependencies of the running environment importable behind it."""
    venv.EnvBuilder(with_pip=False, symlinks=os.name != "nt").create(where)
    bindir = where / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    return python, bindir


@pytest.mark.slow
def test_wheel_runs_fig1_motion_and_resilience_outside_the_source_tree(tmp_path):
    """Build a wheel, install it (without dependencies) into a new virtual environment that
    borrows the running environment's packages, and run ``fmnbench reproduce fig1 --quick``
    from a folder outside the source tree, with no PYTHONPATH."""
    wheel = _build_wheel(tmp_path)
    env_dir = tmp_path / "venv"
    python, bindir = _new_venv(env_dir)
    _run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps",
          "--no-index", wheel], cwd=tmp_path)
    purelib = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"])
                   .stdout.strip())
    (purelib / "_test_install_deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")

    work = tmp_path / "work"
    work.mkdir()
    probe = _run([python, "-c", PROBE], cwd=work)
    seen = json.loads(probe.stdout.splitlines()[-1])
    where = Path(seen["file"]).resolve()
    assert where.is_relative_to(env_dir.resolve()) and not where.is_relative_to(REPO)
    assert seen["configs"] == SHIPPED
    assert seen["sample"]  # the sample point file is package data (README: Point files)
    assert Path(seen["config_dir"]) == where.parent / "configs"

    out = tmp_path / "fig1"
    run = _run([bindir / "fmnbench", "reproduce", "fig1", "--quick", "--out", out], cwd=work)
    assert "not a git repository" not in run.stderr
    assert (out / "fig1.png").is_file()
    prov = json.loads((out / "provenance.json").read_text())
    info = prov["commit_info"]
    assert info["id"] is None and info["branch"] is None and info["dirty"] is None
    assert info["version"] == fmnbench.__version__
    assert Path(info["location"]).resolve() == where.parent

    # the motion run and the R3 study, from the installed package too
    moved = tmp_path / "motion"
    _run([bindir / "fmnbench", "motion", "--robots", "200", "--steps", "3", "--no-plots",
          "--no-progress", "--out", moved], cwd=work)
    assert json.loads((moved / "summary.json").read_text())["steps"] == 3
    res = tmp_path / "resilience"
    _run([bindir / "fmnbench", "resilience", "--quick", "--no-progress", "--out", res],
         cwd=work)
    assert (res / "provenance.json").is_file()


#: Run by the new environment's python: where fmnbench and its configs come from.
PROBE = """
import importlib.resources, json
import fmnbench
from fmnbench.core import config
names = sorted(p.name for p in importlib.resources.files("fmnbench.configs").iterdir()
               if p.name.endswith(".toml"))
sample = importlib.resources.files("fmnbench").joinpath("data", "points.csv").is_file()
print(json.dumps({"file": fmnbench.__file__, "configs": names,
                  "config_dir": str(config.CONFIG_DIR), "sample": sample}))
"""
