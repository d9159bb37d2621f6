"""The documentation runs as written.

Every ```python block of README.md and docs/**/*.md is executed, in file order, the blocks of one
file sharing one namespace (a later block may use what an earlier one defined, as a reader going
down the page would). A block fenced ```python no-run is shown, not run (it needs a robot, a
camera or hours); use that sparingly. A file whose blocks load data skips, naming the paths it
tried, when the shared data folder is absent.

```sh / ```bash blocks are not run, but every `emonav …` command in them and in the README's
command table must name sub-commands and options that the CLI's parser knows.
"""

from __future__ import annotations

import argparse
import functools
import os
import re
import shlex
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC_FILES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FENCE = re.compile(r"^( *)```(\S*)(.*)$")  # indented fences (in a list item) count too
NEEDS_DATA = re.compile(r"load_scene|find_data_root|EMONAV_DATA")
SKIP_MARKERS = {"no-run"}


@dataclass(frozen=True)
class Block:
    path: Path
    line: int  # 1-based line of the opening fence
    language: str
    flags: frozenset[str]
    code: str


def blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a Markdown file, in order."""
    found: list[Block] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m is None:
            i += 1
            continue
        start, indent = i, len(m.group(1))
        language, flags = m.group(2).lower(), frozenset(m.group(3).split())
        i += 1
        body: list[str] = []
        while i < len(lines) and not lines[i].strip().startswith("```"):
            body.append(lines[i][indent:] if lines[i][:indent].isspace() else lines[i])
            i += 1
        assert i < len(lines), f"{path.name}:{start + 1}: code block never closed"
        found.append(Block(path, start + 1, language, flags, "\n".join(body) + "\n"))
        i += 1
    return found


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


PY_FILES = [
    p
    for p in DOC_FILES
    if any(b.language == "python" and not b.flags & SKIP_MARKERS for b in blocks(p))
]


def test_the_docs_have_python_blocks() -> None:
    assert ROOT / "README.md" in PY_FILES


def test_the_readme_is_read_in_ten_minutes() -> None:
    lines = (ROOT / "README.md").read_text(encoding="utf-8").count("\n")
    assert lines <= 300, f"README.md has {lines} lines: move detail into docs/"


@pytest.mark.parametrize("path", DOC_FILES, ids=_name)
def test_block_markers_are_known(path: Path) -> None:
    for block in blocks(path):
        if block.language == "python":
            unknown = block.flags - SKIP_MARKERS
            assert not unknown, f"{_name(path)}:{block.line}: unknown marker {sorted(unknown)}"


@pytest.mark.parametrize("path", PY_FILES, ids=_name)
def test_python_blocks_run_in_order(
    path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    runnable = [b for b in blocks(path) if b.language == "python" and not b.flags & SKIP_MARKERS]
    if any(NEEDS_DATA.search(b.code) for b in runnable):
        from emonav.datasets import find_data_root

        try:
            find_data_root()
        except FileNotFoundError as exc:
            pytest.skip(f"{_name(path)} loads scenes and the shared data folder is absent: {exc}")
    if "MPLBACKEND" not in os.environ:
        monkeypatch.setenv("MPLBACKEND", "Agg")  # no window for a block that plots
    monkeypatch.chdir(tmp_path)  # whatever a block writes lands here
    namespace: dict[str, object] = {"__name__": "__docs__"}
    for block in runnable:
        where = f"{_name(path)}:{block.line}"
        started = time.perf_counter()
        try:
            exec(compile(block.code, where, "exec"), namespace)
        except Exception as exc:
            raise AssertionError(f"the python block at {where} fails: {exc!r}") from exc
        took = time.perf_counter() - started
        assert took < 20.0, f"the python block at {where} took {took:.1f} s: keep blocks quick"


# -- commands ------------------------------------------------------------------------------------


@functools.cache
def _parser() -> argparse.ArgumentParser:
    from emonav.cli import build_parser

    return build_parser()


@functools.cache
def _face_parser() -> argparse.ArgumentParser:
    """`emonav face …` has its own parser (it loads PyTorch only when asked for; `make setup`
    installs it, so a failing import is a failure here, not a skip)."""
    from emonav.face.cli import register

    parser = argparse.ArgumentParser(prog="emonav")
    register(parser.add_subparsers(dest="command", required=True))
    return parser


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {s for action in parser._actions for s in action.option_strings}


def check_command(words: list[str]) -> None:
    """`words` is a command line after `emonav`: each sub-command must exist, each `--option`
    must be one the innermost sub-command takes."""
    parser = _face_parser() if words[:1] == ["face"] else _parser()
    path = ["emonav"]
    for word in words:
        choices = _subparsers(parser)
        if not choices:
            break
        assert word in choices, f"`{' '.join(path)}` has no sub-command {word!r}: {sorted(choices)}"
        parser, path = choices[word], [*path, word]
    assert not _subparsers(parser), f"`{' '.join(path)}` needs a sub-command"
    known = _options(parser)
    for word in words:
        if word.startswith("--"):
            option = word.split("=", 1)[0]
            assert option in known, f"`{' '.join(path)}` has no option {option}: {sorted(known)}"


def _words(command: str) -> list[str]:
    """`emonav bench nav --scene S [--bound]` → ['bench', 'nav', '--scene', 'S', '--bound']."""
    text = command.replace("\\|", "|").replace("[", " ").replace("]", " ").replace("…", " ")
    words = shlex.split(text, comments=True)
    assert words[0] == "emonav", command
    return [w for w in words[1:] if w not in {"|", ">", "&&"}]


def table_commands() -> Iterator[str]:
    """Every `emonav …` in the first cell of the README's command table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Command line", 1)[1].split("\n## ", 1)[0]
    for row in section.splitlines():
        if row.startswith("| `emonav"):
            cell = row.split(" | ", 1)[0]
            yield from re.findall(r"`(emonav[^`]*)`", cell)


def shell_commands() -> Iterator[tuple[str, str]]:
    """Every `emonav …` line of the ```sh / ```bash blocks, continuation lines joined."""
    for path in DOC_FILES:
        for block in blocks(path):
            if block.language not in {"sh", "bash", "shell", "console"}:
                continue
            joined = block.code.replace("\\\n", " ")
            for k, line in enumerate(joined.splitlines()):
                line = line.strip().removeprefix("$ ")
                if line.startswith("emonav "):
                    yield f"{_name(path)}:{block.line}+{k + 1}", line.split("&&")[0]


def test_the_command_table_lists_every_command() -> None:
    listed = {tuple(_words(c)[:1]) for c in table_commands()}
    assert {(name,) for name in _subparsers(_parser())} <= listed | {("--version",)}
    bench = {tuple(_words(c)[:2]) for c in table_commands()}
    for name in _subparsers(_subparsers(_parser())["bench"]):
        assert ("bench", name) in bench, f"`emonav bench {name}` is missing from the table"


@pytest.mark.parametrize("command", list(table_commands()))
def test_table_commands_exist(command: str) -> None:
    words = _words(command)
    if words == ["--version"]:
        assert "--version" in _options(_parser())
        return
    check_command(words)


@pytest.mark.parametrize(("where", "command"), list(shell_commands()), ids=lambda v: str(v))
def test_shell_block_commands_exist(where: str, command: str) -> None:
    check_command(_words(command))
