"""``learn2fold render``: programs, episode files, crease patterns; exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import pytest

from fold_env.sim.episode import load_episode_fold
from learn2fold.cli import main

MODELS = Path(__file__).parent.parent / "reference_models"
DOG = [
    {"op": "valley", "through": [[0, 1], [1, 0]], "moving": [0, 0]},
    {"op": "valley", "through": [[0.75, 0.25], [1, 0.1464466094067262]], "moving": [1, 0]},
    {"op": "valley", "through": [[0.25, 0.75], [0.1464466094067262, 1]], "moving": [0, 1]},
    {"op": "mountain", "through": [[1, 0.75], [0.75, 1]], "moving": [1, 1]},
    {"op": "rotate", "angle": 225},
]


@pytest.fixture
def dog_program(tmp_path: Path) -> Path:
    path = tmp_path / "dog.json"
    path.write_text(json.dumps(DOG))
    return path


def test_program_to_gif_png_card_and_fold(dog_program: Path, tmp_path: Path) -> None:
    base = ["render", "square", "--program", str(dog_program), "--line-mode"]
    gif = tmp_path / "dog.gif"
    assert main([*base, "--out", str(gif), "--size", "96x72", "--frames-per-step", "3"]) == 0
    assert iio.imread(gif, index=None).shape[1:] == (72, 96, 3)
    png = tmp_path / "dog.png"
    assert main([*base, "--out", str(png), "--size", "160x120"]) == 0
    assert iio.imread(png).shape == (120, 160, 3)
    card = tmp_path / "card.png"
    assert main([*base, "--out", str(card), "--card", "--size", "400x200"]) == 0
    assert iio.imread(card).shape == (200, 400, 3)
    fold = tmp_path / "dog.fold"
    assert main([*base, "--out", str(fold)]) == 0
    _, states, actions = load_episode_fold(fold)
    assert len(states) == 6 and actions[-1]["op"] == "rotate"
    # The episode file renders by itself too.
    again = tmp_path / "again.png"
    assert main(["render", str(fold), "--out", str(again), "--size", "160x120"]) == 0
    assert iio.imread(again).shape == (120, 160, 3)


def test_crease_pattern_is_folded_flat(tmp_path: Path) -> None:
    out = tmp_path / "crane.png"
    assert main(["render", str(MODELS / "crane.fold"), "--out", str(out)]) == 0
    img = iio.imread(out)
    assert img.shape == (240, 320, 3) and (img.sum(axis=2) < 700).mean() > 0.05


def test_invalid_step_draws_the_prefix(tmp_path: Path) -> None:
    prog = tmp_path / "bad.json"
    bad = {"op": "valley", "through": [[0, 0], [0, 0]], "moving": [1, 1]}
    prog.write_text(json.dumps([DOG[0], bad]))
    out = tmp_path / "bad.png"
    argv = ["render", "square", "--program", str(prog), "--line-mode", "--out", str(out)]
    assert main(argv) == 1
    assert out.exists()


@pytest.mark.parametrize(
    ("out", "extra", "message"),
    [
        ("x.jpg", [], "must end in"),
        ("x.png", ["--size", "12"], "--size must look like"),
        ("missing/x.png", [], "no such directory"),
    ],
)
def test_bad_usage_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], out: str, extra: list[str], message: str
) -> None:
    argv = ["render", str(MODELS / "dog.fold"), "--out", str(tmp_path / out), *extra]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_unreadable_input_exits_2(tmp_path: Path) -> None:
    assert main(["render", str(tmp_path / "nope.fold"), "--out", str(tmp_path / "x.png")]) == 2
