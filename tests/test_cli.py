"""The learn2fold CLI: info, convert, render-cp; exit codes and messages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import FIXTURES

from fold_env.cp import load
from learn2fold.cli import main


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_info_json_counts_and_checks(capsys: pytest.CaptureFixture[str]) -> None:
    r = run_json(
        capsys, "info", str(FIXTURES / "flat-folder/001_traditional_Sailboat.fold"), "--json"
    )
    assert (r["vertices"], r["edges"], r["faces"]) == (23, 42, 20)
    assert r["edges_by_assignment"] == {"B": 14, "M": 16, "V": 12}
    assert r["boundary"]["valid"] is True
    lc = r["local_checks"]
    assert lc["ok"] and lc["kawasaki_max_error_deg"] < 0.05
    assert lc["maekawa_failures"] == [] and lc["odd_degree_vertices"] == []


def test_info_reports_the_flapping_birds_real_kawasaki_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    r = run_json(capsys, "info", str(FIXTURES / "origami-simulator/flappingBird.svg"), "--json")
    err = r["local_checks"]["kawasaki_max_error_deg"]
    assert 2.0 < err < 3.5, err  # INDEX: approximate coordinates, errors up to ~2.8 deg
    assert r["local_checks"]["kawasaki_failures"]


def test_info_reports_maekawa_failure_of_the_negative_fixture(
    capsys: pytest.CaptureFixture[str],
) -> None:
    r = run_json(capsys, "info", str(FIXTURES / "oriedita/square.cp"), "--json")
    assert r["local_checks"]["maekawa_failures"] != []
    assert r["local_checks"]["ok"] is False


def test_info_text_mode(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(FIXTURES / "flat-folder/002_traditional_Kabuto.fold")]) == 0
    out = capsys.readouterr().out
    assert "faces 18" in out and "locally flat-foldable: yes" in out


def test_info_on_a_graph_without_faces_reports_invalid_boundary(
    capsys: pytest.CaptureFixture[str],
) -> None:
    r = run_json(capsys, "info", str(FIXTURES / "rabbit-ear-mit/two-line.fold"), "--json")
    assert r["boundary"]["valid"] is False and r["faces"] == 0


def test_convert_fold_to_svg_and_back(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = FIXTURES / "flat-folder/002_traditional_Kabuto.fold"
    svg = tmp_path / "kabuto.svg"
    back = tmp_path / "kabuto.fold"
    assert main(["convert", str(src), str(svg)]) == 0
    assert main(["convert", str(svg), str(back), "--canonical"]) == 0
    a, b = load(src), load(back)
    assert (a.n_vertices, a.n_edges, a.n_faces) == (b.n_vertices, b.n_edges, b.n_faces)
    assert a.assignment_counts() == b.assignment_counts()


def test_render_cp_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cp.png"
    assert (
        main(
            [
                "render-cp",
                str(FIXTURES / "rabbit-ear-mit/crane.fold"),
                str(out),
                "--mark-violations",
            ]
        )
        == 0
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 5000


def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.fold"
    bad.write_text('{"vertices_coords": [[0, 0], [1, NaN]], "edges_vertices": [[0, 1]]}')
    assert main(["info", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("learn2fold info: error:") and "bad.fold" in err[0]
    assert main(["info", str(tmp_path / "missing.fold")]) == 2
    assert main(["convert", str(FIXTURES / "fold/diagonal-cp.fold"), str(tmp_path / "x.obj")]) == 2


def test_console_entry_point_runs_as_a_module() -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "learn2fold.cli",
            "info",
            str(FIXTURES / "fold/diagonal-cp.fold"),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["faces"] == 2
