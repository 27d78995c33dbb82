"""The examples run as a user would run them (a subprocess each, small arguments)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_example(name: str, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_random_agent_runs_an_episode() -> None:
    out = run_example("random_agent.py", "--episodes", "1", "--seed", "3")
    assert "=== episode 0: dog_face/" in out and "return " in out


def test_render_episode_writes_a_gif_and_a_png(tmp_path: Path) -> None:
    pytest.importorskip("imageio")
    gif = tmp_path / "ep.gif"
    out = run_example(
        "render_episode.py", "--task", "dog_face", "--out", str(gif), "--frames-per-step", "2"
    )
    assert "success True" in out
    import imageio.v3 as iio

    frames = iio.imread(gif, index=None)
    assert frames.ndim == 4 and frames.shape[0] > 5 and frames.shape[-1] in (3, 4)
    png = iio.imread(gif.with_suffix(".png"))
    assert png.shape == (240, 320, 3) and png.std() > 1.0  # not a blank frame
