"""``learn2fold tasks`` and ``learn2fold data`` on the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fold_env.tasks import SPLITS, all_categories, list_instances
from fold_env.tasks.release import check_release
from learn2fold.cli import main


def test_tasks_list_json_counts(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tasks", "list", "--json", "--no-build"]) == 0
    out = json.loads(capsys.readouterr().out)
    cats = all_categories()
    assert out["summary"]["categories"] == len(cats)
    assert out["summary"]["instances"] == len(list_instances())
    assert out["summary"]["splits"] == {s: len(list_instances(split=s)) for s in SPLITS}
    assert {r["category"] for r in out["categories"]} == {c.name for c in cats}


def test_tasks_verify_on_a_sample_passes(capsys: pytest.CaptureFixture[str]) -> None:
    # A seeded sample of the whole suite, in CI; the full run is benchmarks/origamicode.py.
    assert main(["tasks", "verify", "--sample", "12", "--seed", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["instances"] == 12 and out["summary"]["failed"] == 0


def test_tasks_show_writes_state_cards(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "dog.png"
    assert main(["tasks", "show", "dog_face", "--symmetry", "rot90", "--png", str(png)]) == 0
    out = capsys.readouterr().out
    assert "dog_face/" in out and "valley e" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["tasks", "show", "unicorn"]) == 2
    assert main(["tasks", "show", "dog_face", "--setting", "99999"]) == 2


def test_the_shipped_release_matches_the_code() -> None:
    assert check_release() == []


def test_data_generate_and_stats(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["data", "generate", str(tmp_path), "--transitions", "40", "--no-progress"]
    assert main([*args, "--category", "dog_face"]) == 0
    assert main([*args, "--category", "dog_face", "--seed", "3"]) == 2  # other config
    capsys.readouterr()
    assert main(["data", "stats", str(tmp_path), "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["transitions"] > 0 and stats["kinds"]["expert"]["valid"] > 0
    assert main(["data", "stats", str(tmp_path / "nowhere")]) == 2
