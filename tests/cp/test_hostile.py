"""Hostile input is bounded before the work: a soup of long crossing lines is refused in
well under a second, with one line on stderr and exit status 2, whatever its format."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from fold_env.cp import DEFAULT_LIMITS, load
from fold_env.cp.errors import SizeLimitError
from learn2fold.cli import main


def _soup(n: int, seed: int = 0) -> np.ndarray:
    """``n`` random segments across the unit square (about n²/10 crossings)."""
    return np.random.default_rng(seed).random((n, 2, 2))


def _write_fold(path: Path, seg: np.ndarray) -> None:
    n = len(seg)
    doc = {
        "file_spec": 1.2,
        "vertices_coords": seg.reshape(-1, 2).round(6).tolist(),
        "edges_vertices": [[2 * i, 2 * i + 1] for i in range(n)],
        "edges_assignment": ["V"] * n,
    }
    path.write_text(json.dumps(doc))


def _write_cp(path: Path, seg: np.ndarray) -> None:
    path.write_text("\n".join(f"3 {a:.6f} {b:.6f} {c:.6f} {d:.6f}" for (a, b), (c, d) in seg))


@pytest.mark.parametrize("fmt", ["fold", "cp"])
def test_a_crossing_soup_is_refused_at_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fmt: str
) -> None:
    path = tmp_path / f"soup.{fmt}"
    (_write_fold if fmt == "fold" else _write_cp)(path, _soup(20_004))
    if fmt == "fold":
        assert 1e6 < path.stat().st_size < 3e6  # the 2.1 MB file, give or take
    load_once = path.with_suffix(".warm.fold")  # import what loading needs, outside the clock
    _write_fold(load_once, _soup(3))
    load(load_once)
    wall, cpu = time.perf_counter(), time.process_time()
    code = main(["check", str(path)])
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "max_candidate_pairs" in err[0] and str(path) in err[0]
    assert cpu < 1.0, f"refused after {cpu:.2f} s of CPU ({wall:.2f} s wall)"


def test_the_limit_is_checked_before_the_crossings_are_computed() -> None:
    from fold_env.cp.planarize import planarize

    seg = _soup(20_004)
    t = time.process_time()
    with pytest.raises(SizeLimitError, match="pairs of segments"):
        planarize(seg, ["V"] * len(seg))
    assert time.process_time() - t < 1.0


def test_a_soup_within_the_limits_still_planarizes() -> None:
    from fold_env.cp.io.soup import cp_from_segments

    rng = np.random.default_rng(1)
    y, x = rng.random((30, 2)), rng.random((30, 2))  # lines from side to side
    across = [[[0, a], [1, b]] for a, b in y] + [[[a, 0], [b, 1]] for a, b in x]
    outline = [[[0, 0], [1, 0]], [[1, 0], [1, 1]], [[1, 1], [0, 1]], [[0, 1], [0, 0]]]
    cp = cp_from_segments(np.asarray(across + outline, dtype=float), ["V"] * 60 + ["B"] * 4)
    assert cp.n_faces > 100
    assert cp.provenance["planarized"].n_intersections > 300
    assert DEFAULT_LIMITS.max_candidate_pairs >= 1_000_000
