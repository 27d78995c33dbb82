"""Episodes as multi-frame FOLD: refining states onto the final CP, export/import, and
``learn2fold fold`` in token and line mode."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from test_linefold import REFERENCE, _diagonal_edge, same_crease_pattern
from test_models import PROGRAMS

from fold_env.cp import DanglingIndexError, FormatError, canonicalize, load
from fold_env.cp.io.fold import cp_from_fold
from fold_env.sim.episode import (
    episode_from_fold,
    episode_to_fold,
    load_episode_fold,
    refine_state,
    save_episode_fold,
)
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import folded_image, step_line, unit_square
from fold_env.sim.program_io import (
    LineFoldStep,
    ProgramError,
    line_step_from_dict,
    parse_line_program,
    parse_token_program,
    record_line_episode,
    record_token_episode,
)
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state
from learn2fold.cli import main


@pytest.fixture(scope="module")
def runs() -> dict[str, object]:
    return {name: record_line_episode(PROGRAMS[name]) for name in ("dog", "kabuto", "airplane")}


def _paper_points(cp: object, rng: np.random.Generator, n: int = 40) -> np.ndarray:
    """Vertices, face interior points and random points of the unit square."""
    inner = [np.mean(cp.vertices_coords[list(c)], axis=0) for c in cp.faces_vertices]
    return np.concatenate([cp.vertices_coords, np.asarray(inner), rng.random((n, 2))])


# ----------------------------------------------------------------------------- refine_state
@pytest.mark.parametrize("name", ["dog", "kabuto", "airplane"])
def test_refined_states_verify_and_keep_every_paper_point(name: str, runs: dict) -> None:
    ep = runs[name]
    assert ep.valid
    final = canonicalize(ep.final.cp)[0]
    rng = np.random.default_rng(0)
    pts = _paper_points(final, rng)
    for state in ep.states:
        r = refine_state(state, final)
        assert r.cp is final and r.t == state.t and (r.psi, r.flipped) == (state.psi, state.flipped)
        report = verify_state(r)
        assert report.valid, (state.t, report)
        for p in pts:
            assert np.allclose(folded_image(r, p), folded_image(state, p), atol=1e-12)
        # Same stacking wherever two points overlap: the refined pair orders agree with
        # the parents' (checked through the FOLD frame, which must also round-trip).
        frame = json.loads(json.dumps(r.to_fold_frame()))
        assert FoldState.from_fold_frame(final, frame) == r
        assert np.allclose(frame["vertices_coords"], r.vertices_view)
        # Creases carried: the refined α on edges along old creases, 0 elsewhere.
        assert np.isclose(_folded_length(r), _folded_length(state))


def _folded_length(state: FoldState) -> float:
    return float(state.cp.edges_length[state.alpha != 0].sum())


def test_refine_onto_its_own_pattern_is_the_identity(runs: dict) -> None:
    s = runs["dog"].final
    assert refine_state(s, s.cp) is s
    same = refine_state(s, canonicalize(s.cp)[0])
    assert same.cp is not s.cp and same.key != s.key  # other indices, same state
    assert verify_state(same).valid and len(same.pairs) == len(s.pairs)


def test_refine_orders_follow_the_parent_faces(runs: dict) -> None:
    ep = runs["kabuto"]
    final = ep.final.cp
    for state in ep.states[1:]:
        r = refine_state(state, final)
        from fold_env.sim.episode import _parent_faces

        parent = _parent_faces(state.cp, final)
        for (i, j), a in zip(r.pairs.tolist(), r.above.tolist(), strict=True):
            assert state.order_of(int(parent[i]), int(parent[j])) == a


def test_refine_refuses_a_pattern_that_does_not_refine(runs: dict) -> None:
    s = runs["dog"].final
    with pytest.raises(ValueError, match="does not refine"):
        refine_state(s, unit_square())


# ----------------------------------------------------------------------------- FOLD layout
def test_episode_fold_layout(runs: dict) -> None:
    ep = runs["dog"]
    doc = json.loads(json.dumps(episode_to_fold(ep.states, ep.actions, title="dog")))
    assert doc["frame_classes"] == ["creasePattern"] and doc["file_title"] == "dog"
    assert doc["vertices_coords"] == ep.final.cp.vertices_coords.tolist()
    frames = doc["file_frames"]
    assert len(frames) == len(ep.states) == 5
    n_v, n_e = len(doc["vertices_coords"]), len(doc["edges_vertices"])
    for k, fr in enumerate(frames):
        assert fr["frame_classes"] == ["foldedForm"]
        assert fr["frame_parent"] == 0 and fr["frame_inherit"] is True
        assert len(fr["vertices_coords"]) == n_v and len(fr["edges_foldAngle"]) == n_e
        assert len(fr["edges_assignment"]) == n_e and "faceOrders" in fr
        assert "edges_vertices" not in fr and "faces_vertices" not in fr  # inherited
        assert ("l2f:action" in fr) == (k > 0)
    assert frames[1]["l2f:action"] == json.loads(json.dumps(PROGRAMS["dog"][0].to_dict()))
    # Frame 0 holds every crease with its final assignment: the reference dog face.
    assert same_crease_pattern(cp_from_fold(doc), load(REFERENCE / "dog.fold"))
    # The last frame's assignment is frame 0's (every crease of the dog ends folded).
    assert frames[-1]["edges_assignment"] == doc["edges_assignment"]
    # Other FOLD readers see the folded frames as folded forms of the same CP.
    developed = cp_from_fold(doc, frame=len(frames))
    assert developed.n_faces == len(doc["faces_vertices"])


def test_episode_round_trip(runs: dict, tmp_path: Path) -> None:
    ep = runs["airplane"]
    final = canonicalize(ep.final.cp)[0]
    path = tmp_path / "airplane.fold"
    doc = save_episode_fold(path, ep.states, ep.actions, final_cp=final)
    cp, states, actions = load_episode_fold(path)
    assert np.array_equal(cp.vertices_coords, final.vertices_coords)
    assert np.array_equal(cp.edges_vertices, final.edges_vertices)
    assert states == [refine_state(s, final) for s in ep.states]
    assert actions[0] is None and actions[1:] == json.loads(json.dumps(ep.actions[1:]))
    assert all(verify_state(s).valid for s in states)
    again = episode_from_fold(json.dumps(doc))
    assert again[1] == states


def test_episode_to_fold_accepts_actions_without_the_start(runs: dict) -> None:
    ep = runs["dog"]
    doc = episode_to_fold(ep.states, ep.actions[1:])
    assert "l2f:action" not in doc["file_frames"][0]
    with pytest.raises(ValueError):
        episode_to_fold(ep.states, ep.actions[2:])
    with pytest.raises(ValueError):
        episode_to_fold([], [])


def _episode_doc(runs: dict) -> dict:
    ep = runs["dog"]
    return json.loads(json.dumps(episode_to_fold(ep.states, ep.actions)))


@pytest.mark.parametrize(
    "corrupt",
    [
        lambda d: d.pop("file_frames"),
        lambda d: d.__setitem__("file_frames", []),
        lambda d: d.__setitem__("frame_classes", ["foldedForm"]),
        lambda d: d.pop("faces_vertices"),
        lambda d: d["file_frames"][2].__setitem__("vertices_coords", [[0, 0]]),
        lambda d: d["file_frames"][2].__setitem__("vertices_coords", "nope"),
        lambda d: d["file_frames"][2].__setitem__("edges_foldAngle", [0]),
        lambda d: d["file_frames"][2].__setitem__("faceOrders", [[0, 0, 1]]),
        lambda d: d["file_frames"][2].__setitem__("faceOrders", [[0, 99, 1]]),
        lambda d: d["file_frames"][2].__setitem__("faceOrders", [[0, 1, 2]]),
        lambda d: d["file_frames"][2].__setitem__("faceOrders", {"a": 1}),
        lambda d: d["file_frames"][2].__setitem__("l2f:rho", [2.0] * len(d["edges_vertices"])),
        lambda d: d["file_frames"][2].__setitem__("l2f:psi", "one"),
        lambda d: d["file_frames"][2].__setitem__("l2f:action", [1, 2]),
        lambda d: d["file_frames"][2].__setitem__("edges_vertices", [[0, 1]]),
        lambda d: d["file_frames"][2].__setitem__("frame_parent", 7),
    ],
)
def test_malformed_episode_documents_raise_format_errors(runs: dict, corrupt: object) -> None:
    doc = _episode_doc(runs)
    corrupt(doc)  # type: ignore[operator]
    with pytest.raises(FormatError):
        episode_from_fold(doc)


def test_a_bad_final_cp_raises_the_cps_own_typed_error(runs: dict) -> None:
    doc = _episode_doc(runs)
    doc["edges_vertices"][0] = [0, 99]
    with pytest.raises(DanglingIndexError, match="edge 0"):
        episode_from_fold(doc)


def test_malformed_episode_text_names_the_source() -> None:
    with pytest.raises(FormatError, match=r"ep\.fold"):
        episode_from_fold("{not json", source="ep.fold")
    with pytest.raises(FormatError):
        episode_from_fold("[1, 2]")


# ----------------------------------------------------------------------------- programs
@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_line_step_dicts_round_trip(name: str) -> None:
    for step in PROGRAMS[name]:
        data = json.loads(json.dumps(step.to_dict()))
        assert line_step_from_dict(data) == step


def test_line_fold_steps_round_trip_and_replay_the_dog() -> None:
    # The dog face as Line-Folder steps: the view-frame lines its paper-point steps use.
    sim = Level0Sim()
    state = FoldState.initial(unit_square())
    steps = []
    for step in PROGRAMS["dog"]:
        (ux, uy), d = step_line(state, step)
        lf = LineFoldStep(step.op, line=((ux, uy), d))
        steps.append(lf)
        assert line_step_from_dict(json.loads(json.dumps(lf.to_dict()))) == lf
        state = sim.fold_line(state, [[ux, uy], d], op=step.op).next_state
    ep = record_line_episode(steps)
    assert ep.valid and same_crease_pattern(
        ep.final.cp.replace(edges_assignment=ep.final.z.tolist()), load(REFERENCE / "dog.fold")
    )


@pytest.mark.parametrize(
    "entry",
    [
        "valley",
        {"op": "valley"},
        {"op": "squish", "line": [[1, 0], 0.5]},
        {"op": "valley", "line": [[0, 0], 0.5]},
        {"op": "valley", "line": [[1, 0]]},
        {"op": "valley", "line": [[1, 0], 0.5], "scope": "flap"},
        {"op": "valley", "line": [[1, 0], 0.5], "flap_point": [0, 0]},
        {"op": "valley", "line": [[1, 0], 0.5], "scope": "some"},
        {"op": "valley", "line": [[1, 0], 0.5], "colour": "red"},
        {"op": "valley", "through": [[0, 0], [1, 1]]},
        {"op": "valley", "through": [[0, 0]], "moving": [1, 0]},
        {"op": "valley", "through": [[0, 0], [1, "x"]], "moving": [1, 0]},
        {"op": "valley", "through": [[0, 0], [1, 1]], "moving": [1, 0], "flap": [1, 0]},
        {"op": "rotate", "angle": 30},
        {"op": "turn_over", "line": [[1, 0], 0.5]},
    ],
)
def test_malformed_line_steps_name_the_step(entry: object) -> None:
    with pytest.raises(ProgramError, match="step 2"):
        parse_line_program([{"op": "turn_over"}, entry], source="p.json")


@pytest.mark.parametrize(
    "entry", ["valley e99 left all 180", {"op": "fold"}, 3, [0, 1], "{bad json", None]
)
def test_malformed_token_steps_name_the_step(entry: object) -> None:
    with pytest.raises(ProgramError, match="step 1"):
        parse_token_program([entry], n_edges=10)


def test_token_programs_accept_objects_text_and_vectors() -> None:
    acts = parse_token_program(
        [
            {"op": "valley", "edge": 3, "side": "left", "scope": "all", "angle": 180},
            "mountain e4 right flap 180",
            '{"op": "turn_over", "edge": null, "side": null, "scope": null, "angle": null}',
            [12, 0, 0, 0, 1],
        ],
        n_edges=10,
    )
    assert [a.to_text() for a in acts] == [
        "valley e3 left all 180",
        "mountain e4 right flap 180",
        "turn_over - - - -",
        "rotate - - - 90",
    ]
    with pytest.raises(ProgramError):
        parse_token_program({"not": "a list"})
    with pytest.raises(ProgramError):
        parse_token_program("not json")


def test_stop_ends_a_token_episode() -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    e, side = _diagonal_edge(ref)
    ep = record_token_episode(
        ref, [f"valley e{e} {side} all 180", "stop - - - -", "turn_over - - - -"]
    )
    assert ep.valid and ep.stopped and len(ep.states) == 3 and len(ep.results) == 2


# ----------------------------------------------------------------------------- the CLI
def _write(path: Path, data: object) -> str:
    path.write_text(json.dumps(data))
    return str(path)


def test_cli_line_mode_dog_reproduces_the_reference(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    prog = _write(tmp_path / "dog.json", [s.to_dict() for s in PROGRAMS["dog"]])
    out, gif = tmp_path / "dog.fold", tmp_path / "dog.gif"
    argv = ["fold", "square", "--line-mode", "--program", prog, "--out", str(out)]
    pytest.importorskip("imageio")
    assert main([*argv, "--gif", str(gif)]) == 0
    text = capsys.readouterr().out.splitlines()
    assert len([line for line in text if line.startswith("step ")]) == 4
    assert all(": ok (" in line for line in text[:4])
    doc = json.loads(out.read_text())
    assert same_crease_pattern(cp_from_fold(doc), load(REFERENCE / "dog.fold"))
    cp, states, _ = episode_from_fold(doc)
    assert len(states) == 5 and [s.t for s in states] == [0, 1, 2, 3, 4]
    assert all(verify_state(s).valid for s in states)
    # Line-mode episodes are written on the canonical final CP.
    canon = canonicalize(cp)[0]
    assert np.array_equal(canon.edges_vertices, cp.edges_vertices)
    import imageio.v3 as iio

    frames = iio.imread(gif, index=None)
    assert frames.shape[0] == 5
    # --json: the report has every step's verdict.
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["valid"] and report["failed_step"] is None and report["mode"] == "line"
    for row in report["steps"]:
        assert row["valid"] and row["reason"] == "ok" and row["time_ms"] >= 0
        assert set(row["attribution"]) >= {"vertices", "edges", "faces", "message"}


def test_cli_token_mode_on_a_fixed_cp(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    e, side = _diagonal_edge(ref)
    prog = _write(
        tmp_path / "p.json",
        [
            {"op": "valley", "edge": e, "side": side, "scope": "all", "angle": 180},
            "turn_over - - - -",
            "rotate - - - 90",
        ],
    )
    out = tmp_path / "t.fold"
    argv = ["fold", str(REFERENCE / "dog.fold"), "--canonical", "--program", prog]
    assert main([*argv, "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["mode"] == "token" and [r["valid"] for r in report["steps"]] == [True] * 3
    cp, states, actions = load_episode_fold(out)
    assert np.array_equal(cp.edges_vertices, ref.edges_vertices)  # the canonical ids
    assert actions[1] == {"op": "valley", "edge": e, "side": side, "scope": "all", "angle": 180}
    assert actions[3]["op"] == "rotate" and states[3].psi == 6 and states[3].flipped
    sim = Level0Sim()
    replay = sim.step(ref, FoldState.initial(ref), actions[1]).next_state
    assert states[1] == replay
    # Frame 0: the folded diagonal is a valley; creases never folded keep the CP's labels.
    doc = json.loads(out.read_text())
    assert all(doc["edges_assignment"][k] == "V" for k in np.flatnonzero(replay.alpha).tolist())
    untouched = [k for k in range(ref.n_edges) if replay.rho[k] == 0]
    assert [doc["edges_assignment"][k] for k in untouched] == ref.edges_assignment[
        untouched
    ].tolist()


def test_cli_stops_at_the_first_invalid_step(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    e, side = _diagonal_edge(ref)
    boundary = int(np.flatnonzero(ref.edges_is_boundary)[0])
    prog = _write(
        tmp_path / "p.json",
        [f"valley e{e} {side} all 180", f"valley e{boundary} left all 180", "turn_over - - - -"],
    )
    out = tmp_path / "t.fold"
    argv = ["fold", str(REFERENCE / "dog.fold"), "--canonical", "--program", prog]
    assert main([*argv, "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "step 2:" in text and "INVALID edge_not_crease" in text and "step 3:" not in text
    _, states, actions = load_episode_fold(out)
    assert len(states) == 2 and actions[1]["edge"] == e  # the valid prefix
    # Line mode: the dog face with a step whose line point is off the paper.
    steps = [s.to_dict() for s in PROGRAMS["dog"][:2]]
    steps.append({"op": "valley", "through": [[1, 0], [2, 2]], "moving": [1, 1]})
    prog = _write(tmp_path / "l.json", steps)
    out = tmp_path / "l.fold"
    argv = ["fold", "square", "--line-mode", "--program", prog, "--out", str(out), "--json"]
    assert main(argv) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["failed_step"] == 3 and report["steps"][2]["reason"] == "precondition"
    assert report["steps"][2]["attribution"]["message"]
    assert len(load_episode_fold(out)[1]) == 3


@pytest.mark.parametrize(
    ("program", "line_mode"),
    [
        ("{not json", False),
        ({"op": "valley"}, False),
        (["valley e999 left all 180"], False),
        (["squish e1 left all 180"], False),
        ([{"op": "valley", "line": [[1, 0]]}], True),
        ([42], True),
    ],
)
def test_cli_malformed_program_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], program: object, line_mode: bool
) -> None:
    path = tmp_path / "p.json"
    path.write_text(program if isinstance(program, str) else json.dumps(program))
    out = tmp_path / "o.fold"
    src = "square" if line_mode else str(REFERENCE / "dog.fold")
    argv = ["fold", src, "--program", str(path), "--out", str(out)]
    assert main(argv + (["--line-mode"] if line_mode else [])) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("learn2fold fold: error:") and "p.json" in err[0]
    assert not out.exists()


def test_cli_bad_files_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    prog = _write(tmp_path / "p.json", [])
    assert main(["fold", "square", "--program", prog, "--out", str(tmp_path / "o.fold")]) == 2
    assert main(["fold", "square", "--line-mode", "--program", str(tmp_path / "none.json"),
                 "--out", str(tmp_path / "o.fold")]) == 2  # fmt: skip
    assert main(["fold", "square", "--line-mode", "--program", prog,
                 "--out", str(tmp_path / "no" / "dir.fold")]) == 2  # fmt: skip
    assert len(capsys.readouterr().err.strip().splitlines()) == 3
    # An empty program is fine: the episode is the start state alone.
    assert main(["fold", "square", "--line-mode", "--program", prog,
                 "--out", str(tmp_path / "o.fold")]) == 0  # fmt: skip
    assert len(load_episode_fold(tmp_path / "o.fold")[1]) == 1


def test_cli_gif_without_imageio_says_what_to_install(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "imageio", None)  # import imageio -> ImportError
    prog = _write(tmp_path / "p.json", [])
    argv = ["fold", "square", "--line-mode", "--program", prog, "--out", str(tmp_path / "o.fold")]
    assert main([*argv, "--gif", str(tmp_path / "o.gif")]) == 2
    err = capsys.readouterr().err
    assert "render" in err and "imageio" in err and not (tmp_path / "o.gif").exists()
