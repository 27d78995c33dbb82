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


# ----------------------------------------------------------------------------- check
FF = FIXTURES / "flat-folder"


def test_check_takes_several_files_one_json_line_each(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    files = [FF / "002_traditional_Kabuto.fold", FF / "001_ku_Bad_Twist.fold"]
    assert main(["check", *map(str, files), "--json", "--count-layer-orders"]) == 1
    lines = capsys.readouterr().out.strip().splitlines()
    reports = [json.loads(line) for line in lines]
    assert [r["file"] for r in reports] == [str(f) for f in files]
    assert [r["reason"] for r in reports] == ["ok", "no_layer_order"]
    assert reports[0]["layer_orders"] == 9
    # a bad file among good ones: its own line (stdout and stderr), exit 2 overall
    missing = tmp_path / "missing.fold"
    assert main(["check", str(files[0]), str(missing), "--json"]) == 2
    out, err = capsys.readouterr()
    rows = [json.loads(line) for line in out.strip().splitlines()]
    assert rows[0]["flat_foldable"] is True and "error" in rows[1]
    assert len(err.strip().splitlines()) == 1 and str(missing) in err


def test_check_text_reports_tolerated_kawasaki_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(FF / "025_lang_Golden_Weave.fold"), "--count-layer-orders"]) == 0
    out = capsys.readouterr().out
    assert "flat-foldable" in out and "warning: Kawasaki error up to 0.00313" in out
    assert "valid layer orders: 4194304" in out and "precision: eps" in out
    # one exact tolerance for every vertex: the old verdict, exit 1
    assert main(["check", str(FF / "025_lang_Golden_Weave.fold"), "--kawasaki-tol", "5.73e-4"]) == 1
    assert "NOT flat-foldable (kawasaki)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["check", "--limit", "0"], "--limit"),
        (["check", "--limit", "ten"], "--limit"),
        (["check", "--kawasaki-tol", "-1"], "--kawasaki-tol"),
        (["check", "--kawasaki-tol", "nan"], "--kawasaki-tol"),
        (["check", "--frame", "-1"], "--frame"),
        (["info", "--frame", "-2"], "--frame"),
        (["info", "--kawasaki-tol", "0"], "--kawasaki-tol"),
        (["convert", "--frame", "x", "out.fold"], "--frame"),
        (["render-cp", "--frame", "-1", "out.png"], "--frame"),
        (["fold", "--program", "p.json", "--out", "o.fold", "--frame-ms", "0"], "--frame-ms"),
    ],
)
def test_every_numeric_flag_is_validated_on_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], flag: str
) -> None:
    cmd, *rest = argv
    with pytest.raises(SystemExit) as exc:
        main([cmd, str(FF / "002_traditional_Kabuto.fold"), *rest])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"learn2fold {cmd}: error: argument {flag}")


def test_fold_square_without_line_mode_says_what_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    program = Path(__file__).resolve().parents[1] / "examples" / "programs" / "dog.json"
    argv = ["fold", "square", "--program", str(program), "--out", str(tmp_path / "o.fold")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "add --line-mode" in err[0]
    assert not (tmp_path / "o.fold").exists()


def test_check_png_of_several_files_needs_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    files = [str(FF / "002_traditional_Kabuto.fold"), str(FF / "052_traditionaloripa_House.fold")]
    assert main(["check", *files, "--png", str(tmp_path / "one.png")]) == 2
    assert "folder" in capsys.readouterr().err
    assert main(["check", *files, "--png", str(tmp_path / "pics")]) == 0
    assert sorted(p.name for p in (tmp_path / "pics").iterdir()) == [
        "002_traditional_Kabuto.png",
        "052_traditionaloripa_House.png",
    ]


def test_commands_are_imported_on_use() -> None:
    from fold_env.sim import aot

    # without the ahead-of-time kernels numba runs the check, and numba imports scipy
    scipy = "'scipy.spatial', 'scipy.sparse', 'numba'" if aot.available() else ""
    code = (
        "import sys; from learn2fold.cli import main; "
        f"code = main(['check', {str(FF / '052_traditionaloripa_House.fold')!r}]); "
        "mods = [m for m in ('learn2fold.commands.data', 'learn2fold.commands.train', "
        f"'fold_env.dataengine.engine', 'torch', 'gymnasium', {scipy}) if m in sys.modules]; "
        "print(code, mods)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip().splitlines()[-1] == "0 []"
    from learn2fold import cli

    assert len(cli.COMMANDS) == 12 and cli.COMMANDS[2].__name__.endswith(".check")
    help_text = cli.build_parser().format_help()
    assert all(name in help_text for name in ("check", "render-cp", "eval", "tasks"))


@pytest.mark.parametrize(
    "name", ["origami-simulator/squareBase.svg", "flat-folder/002_traditional_Kabuto.fold"]
)
def test_solve_folds_a_crease_pattern_drawn_by_others_and_the_program_replays(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    """Origami Simulator's square base and Flat-Folder's traditional kabuto (CPs nobody
    wrote a program for, drawn unlike OrigamiCode's): the full agent reaches the
    flat-folded form with valid steps only, and ``learn2fold fold`` replays the program
    it wrote to the same folded state."""
    cp = FIXTURES / name
    program, solved, episode = tmp_path / "p.json", tmp_path / "s.fold", tmp_path / "e.fold"
    argv = ["solve", str(cp), "--json", "--program", str(program), "--out", str(solved)]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["success"] and report["goal_dist"] == 0 and report["step_valid"] == 1.0
    steps = json.loads(program.read_text())
    assert len(steps) == report["steps"] >= 1
    assert len(report["instructions"]) == len(steps)  # one diagram caption per step
    assert main(["fold", str(cp), "--program", str(program), "--out", str(episode)]) == 0
    replay, original = json.loads(episode.read_text()), json.loads(solved.read_text())
    assert len(replay["file_frames"]) == len(steps) + 1  # the start and one per step
    assert replay["file_frames"][-1] == original["file_frames"][-1]


def test_demo_folds_its_test_ood_crane(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The main job: the default demo's crane (a structure no training instance has)
    reaches the target, and the episode and state cards are written."""
    assert main(["demo", "--out", str(tmp_path), "--no-gif"]) == 0
    out = capsys.readouterr().out
    assert "crane/" in out.splitlines()[0] and "reached the target" in out
    assert (tmp_path / "demo.fold").exists() and (tmp_path / "demo_cards.png").exists()


def test_solve_refuses_an_unknown_planner_constant(capsys: pytest.CaptureFixture[str]) -> None:
    cp = FIXTURES / "fold" / "diagonal-cp.fold"
    assert main(["solve", str(cp), "--mpc", "no_such_constant=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no_such_constant" in err[0]


def test_a_reader_that_stops_early_is_not_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    # `learn2fold tasks show crane | head -1`: the pipe closes before the output ends.
    import io
    import os

    r, w = os.pipe()
    os.close(r)
    out = io.TextIOWrapper(os.fdopen(w, "wb", buffering=0), write_through=True)
    monkeypatch.setattr("sys.stdout", out)
    try:
        assert main(["tasks", "show", "dog_face"]) == 0
    finally:
        out.close()
