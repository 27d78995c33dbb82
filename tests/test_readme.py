"""The README's code runs as written: every ``python`` block is executed from the
repository root, and every shell command's input files exist (its ``learn2fold``
commands also parse with the real command line)."""

from __future__ import annotations

import glob
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def commands() -> list[list[str]]:
    out = []
    for block in blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].split(" # ")[0].strip()
            if line and not line.startswith("#"):
                out.append(shlex.split(line))
    return out


def test_the_readme_has_code() -> None:
    assert len(blocks("python")) >= 2 and len(commands()) >= 10


@pytest.mark.parametrize("k", range(len(blocks("python"))))
def test_python_block_runs_as_written(
    k: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(ROOT)
    code = compile(blocks("python")[k], f"README.md, python block {k + 1}", "exec")
    exec(code, {"__name__": "__readme__"})
    capsys.readouterr()


def _expand(arg: str) -> list[str]:
    if any(c in arg for c in "*?["):
        found = sorted(glob.glob(str(ROOT / arg)))
        assert found, f"README: {arg} matches no file"
        return found
    return [arg]


@pytest.mark.parametrize("argv", commands(), ids=lambda a: " ".join(a)[:60])
def test_shell_command_inputs_exist(argv: list[str]) -> None:
    tool, *rest = argv
    if tool == "bash":
        assert (ROOT / rest[0]).is_file(), rest[0]
        return
    if tool == "pip":
        return
    assert tool == "learn2fold", f"README: unexpected command {tool}"
    from learn2fold.cli import build_parser

    args = build_parser().parse_args([x for a in rest for x in _expand(a)])
    inputs = {
        "info": ["file"],
        "check": ["files"],
        "convert": ["input"],
        "render-cp": ["file"],
        "fold": ["file", "program"],
        "render": ["file", "program"],
    }.get(args.command, [])
    for name in inputs:
        value = getattr(args, name)
        for path in value if isinstance(value, list) else [value]:
            if path is None or (path == "square" and getattr(args, "line_mode", False)):
                continue
            assert (ROOT / path).is_file(), f"README: {' '.join(argv)}: no file {path}"
