"""README.md works as written: every ```python block runs, every ``fmnbench`` command line of a
```bash block parses (command, options, their values), and the quick ones (``fmnbench graph``,
a few seconds each) run, each in an empty temporary folder.

A block may be skipped only with a visible reason in the README: an HTML comment
``<!-- no-test: REASON -->`` on the line just above it.
"""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
NO_TEST = re.compile(r"<!--\s*no-test:\s*(\S.*?)\s*-->")
#: subcommands whose README lines run here (the others are parsed only: minutes each)
QUICK = ("graph",)


def readme_blocks(text: str) -> list[dict]:
    """The fenced blocks of ``text``: language, first line number, code, and the no-test
    reason written just above the fence (None if none)."""
    lines = text.splitlines()
    blocks, k = [], 0
    while k < len(lines):
        m = re.match(r"^```(\S*)\s*$", lines[k])
        if not m:
            k += 1
            continue
        start = k
        k += 1
        while k < len(lines) and not lines[k].startswith("```"):
            k += 1
        above = lines[start - 1] if start else ""
        skip = NO_TEST.search(above)
        blocks.append({"lang": m.group(1), "line": start + 1,
                       "code": "\n".join(lines[start + 1:k]) + "\n",
                       "skip": skip.group(1) if skip else None})
        k += 1
    return blocks


BLOCKS = readme_blocks(README.read_text())
PYTHON = [b for b in BLOCKS if b["lang"] == "python"]
SHELL = [b for b in BLOCKS if b["lang"] in ("bash", "sh")]


def command_lines(blocks) -> list[tuple[int, list[str]]]:
    """(README line, argv after ``fmnbench``) of every line that starts with ``fmnbench``."""
    out = []
    for b in blocks:
        for off, line in enumerate(b["code"].splitlines()):
            words = shlex.split(line, comments=True)
            if words and words[0] == "fmnbench":
                out.append((b["line"] + 1 + off, words[1:]))
    return out


COMMANDS = command_lines(b for b in SHELL if b["skip"] is None)


def test_readme_has_the_snippets_it_should():
    # the parser found them (a broken fence would silently test nothing)
    assert len(PYTHON) >= 4
    assert len(COMMANDS) >= 15
    assert sum(args[0] in QUICK for _, args in COMMANDS) >= 4


def test_every_fenced_command_is_in_a_tested_block():
    """A ``fmnbench`` line in an untagged block would escape the tests: tag it ```bash."""
    for b in BLOCKS:
        if b["lang"] not in ("bash", "sh"):
            assert not any(ln.strip().startswith("fmnbench ") for ln in b["code"].splitlines()), \
                f"README.md line {b['line']}: a fmnbench command outside a ```bash block"


def test_skips_are_rare_and_explained():
    skipped = [b for b in BLOCKS if b["skip"] is not None]
    assert len(skipped) <= 2, [b["line"] for b in skipped]


def _in_empty_folder(tmp_path, monkeypatch):
    """An empty folder with the repository's sample data at the paths the README names."""
    for rel in ("fmnbench/data", "tests/data"):
        shutil.copytree(REPO / rel, tmp_path / rel)
    monkeypatch.chdir(tmp_path)


@pytest.mark.parametrize("block", [b for b in PYTHON if b["skip"] is None],
                         ids=lambda b: f"line{b['line']}")
def test_python_snippet_runs(block, tmp_path, monkeypatch):
    _in_empty_folder(tmp_path, monkeypatch)
    code = compile(block["code"], f"README.md:{block['line']}", "exec")
    exec(code, {"__name__": "__readme__"})


def _parse(args: list[str]):
    """Parse ``fmnbench ARGS`` as click would, without running the command."""
    ctx = cli.make_context("fmnbench", list(args))
    with ctx:
        # click >= 8.2 keeps the subcommand in _protected_args (protected_args is deprecated)
        head = ctx._protected_args if hasattr(ctx, "_protected_args") else ctx.protected_args
        rest = [*head, *ctx.args]
        name, cmd, sub = cli.resolve_command(ctx, rest)
        sub_ctx = cmd.make_context(name, sub, parent=ctx)
        return name, sub_ctx.params


@pytest.mark.parametrize("where,args", COMMANDS, ids=[f"line{w}" for w, _ in COMMANDS])
def test_shell_command_parses(where, args, monkeypatch):
    from fmnbench.registry import FIGURES

    monkeypatch.chdir(REPO)  # the paths the README names, relative to a checkout
    name, params = _parse(args)
    if name == "reproduce":
        assert params["figure"] in (*FIGURES, "all"), f"README.md line {where}"


QUICK_COMMANDS = [(w, a) for w, a in COMMANDS if a[0] in QUICK]


@pytest.mark.parametrize("where,args", QUICK_COMMANDS, ids=[f"line{w}" for w, _ in QUICK_COMMANDS])
def test_quick_shell_command_runs(where, args, tmp_path, monkeypatch):
    _in_empty_folder(tmp_path, monkeypatch)
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, f"README.md line {where}: {res.output}"
    assert "Error" not in res.output


def test_block_parser_reads_reasons_and_languages():
    text = "a\n<!-- no-test: needs triangle -->\n```python\nx = 1\n```\n```bash\nfmnbench -h\n```\n"
    blocks = readme_blocks(text)
    assert [(b["lang"], b["line"], b["skip"]) for b in blocks] == [
        ("python", 3, "needs triangle"), ("bash", 6, None)]
    assert command_lines(blocks) == [(7, ["-h"])]
