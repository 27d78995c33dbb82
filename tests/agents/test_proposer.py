"""The LM proposer (agents/proposer): grammar, likelihoods, bans, exact top-k, training,
checkpoints. Small and fast: tiny models on the dog face (21 edges, 4-step programs)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch

from agents.proposer import Proposer, ProposerLM, WordTokenizer
from agents.proposer.config import ModelConfig, TrainConfig
from agents.proposer.decode import sample_ids, top_k_ids
from agents.proposer.model import Context
from agents.proposer.vocab import (
    ANGLES,
    N_ANGLE,
    N_OP,
    action_to_ids,
    ids_to_action,
    n_slots_used,
)
from fold_env.sim.actions import ANGLE_BINS, OPS, ROTATE_BINS, FoldAction, Op, uses_slots
from fold_env.tasks import get_instance
from learnkit.checkpoint import CheckpointError

DOG = "dog_face/ear=0.3,tilt=5,chin=0.25/identity"
DOGS = [
    "dog_face/ear=0.3,tilt=5,chin=0.25/identity",
    "dog_face/ear=0.3,tilt=5,chin=0.25/flip_y",
    "dog_face/ear=0.3,tilt=5,chin=0.25/rot90",
]
PROMPT = "Fold an origami dog's face with large ears."


def tiny_proposer(seed: int = 0, **kw) -> Proposer:
    tok = WordTokenizer.build([PROMPT, "fold a crane", "a paper dog"])
    torch.manual_seed(seed)
    cfg = ModelConfig(vocab_size=len(tok), d_model=32, n_layer=1, n_head=2, gnn_layers=1, **kw)
    return Proposer(ProposerLM(cfg), tok)


def all_action_ids(n_edges: int) -> list[tuple[int, ...]]:
    """Every action the grammar admits on a CP with ``n_edges`` edges, from the op table
    (written independently of vocab.slot_mask)."""
    out = []
    for o, op in enumerate(OPS):
        ue, us, uc, ua = uses_slots(op)
        edges = range(1, n_edges + 1) if ue else [0]
        sides = [1, 2] if us else [0]
        scopes = [1, 2] if uc else [0]
        bins = (ROTATE_BINS if op is Op.ROTATE else ANGLE_BINS) if ua else []
        angles = [1 + ANGLES.index(b) for b in bins] if ua else [0]
        out += [(o, *r) for r in itertools.product(edges, sides, scopes, angles)]
    return out


@pytest.fixture(scope="module")
def dog():
    return get_instance(DOG)


@pytest.fixture(scope="module")
def prop():
    return tiny_proposer()


# ----------------------------------------------------------------------------- vocab
def test_every_action_round_trips_through_slot_ids():
    for ids in all_action_ids(5):
        a = ids_to_action(ids, n_edges=5)
        assert action_to_ids(a) == ids
        assert n_slots_used(a) == 1 + sum(x > 0 for x in ids[1:])


class _StubModel:
    """Random logits of the right shapes: the grammar alone must keep decoding well formed."""

    def __init__(self, seed: int, scale: float) -> None:
        self.g = torch.Generator().manual_seed(seed)
        self.scale = scale
        self.head_op = torch.nn.Linear(1, N_OP)

    def _logits(self, ctx: Context, j: int, r: int) -> torch.Tensor:
        width = (N_OP, 1 + ctx.edge_h.shape[1], 3, 3, N_ANGLE)[j]
        return self.scale * torch.randn(r, width, generator=self.g)

    def next_logits(self, ctx, tokens):
        return self._logits(ctx, tokens.shape[1], tokens.shape[0])

    def slot_logits(self, ctx, tokens):
        return [self._logits(ctx, j, tokens.shape[0]) for j in range(tokens.shape[1] + 1)]


def _stub_context(n_edges: int, e_pad: int) -> Context:
    mask = torch.ones(1, 3, dtype=torch.bool)
    h = torch.zeros(1, e_pad, 4)
    em = torch.arange(e_pad)[None] < n_edges
    return Context([], mask, h, h, em, torch.tensor([n_edges]))


def _grammar_case(seed: int, n_edges: int, pad: int, scale: float, temp: float, top_p: float):
    model = _StubModel(seed, scale)
    ctx = _stub_context(n_edges, n_edges + pad)
    ids, logp, _ = sample_ids(model, ctx, 16, temperature=temp, top_p=top_p)
    for row in ids.tolist():
        a = ids_to_action(row, n_edges=n_edges)  # raises on an ill-formed action
        assert a.edge is None or 0 <= a.edge < n_edges
    assert torch.isfinite(logp).all()
    for ranked in top_k_ids(model, ctx, 5):
        for row, _ in ranked:
            ids_to_action(row, n_edges=n_edges)


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # the dev extra brings hypothesis

    def test_grammar_never_emits_ill_formed_actions():
        for seed in range(30):
            _grammar_case(seed, 1 + seed % 9, seed % 4, 10.0 ** (seed % 3), 0.5 + seed % 3, 0.9)

else:

    @settings(max_examples=60, deadline=None)
    @given(
        seed=st.integers(0, 10**6),
        n_edges=st.integers(1, 12),
        pad=st.integers(0, 5),
        scale=st.sampled_from([0.1, 1.0, 30.0, 1e4]),
        temp=st.floats(0.1, 5.0),
        top_p=st.floats(0.05, 1.0),
    )
    def test_grammar_never_emits_ill_formed_actions(seed, n_edges, pad, scale, temp, top_p):
        """Whatever the logits, every sampled or top-k action parses and its edge is one of
        this CP's (padding edges never chosen)."""
        _grammar_case(seed, n_edges, pad, scale, temp, top_p)


# ----------------------------------------------------------------------------- likelihood
def _manual_logp(prop: Proposer, dog, state, history, action: FoldAction) -> float:
    """log π(a) from the raw slot logits and the op table, independently of decode.py."""
    ctx = prop.encode(PROMPT, dog, state, history)
    ids = torch.tensor([action_to_ids(action)])
    with torch.no_grad():
        logits = prop.model.slot_logits(ctx, ids[:, :4])
    n_e = dog.cp.n_edges
    ue, us, uc, ua = uses_slots(action.op)
    allowed = [
        list(range(N_OP)),
        list(range(1, n_e + 1)) if ue else [0],
        [1, 2] if us else [0],
        [1, 2] if uc else [0],
        (
            [1 + ANGLES.index(b) for b in (ROTATE_BINS if action.op is Op.ROTATE else ANGLE_BINS)]
            if ua
            else [0]
        ),
    ]
    total = 0.0
    for j in range(5):
        row = logits[j][0].double()
        lse = torch.logsumexp(row[allowed[j]], 0)
        total += float(row[int(ids[0, j])] - lse)
    return total


def test_sampled_logp_is_the_sum_of_its_slot_logprobs(prop, dog):
    state, hist = dog.states[2], dog.actions[:2]
    props = prop.propose(PROMPT, dog, state, hist, k=8, temperature=1.3, top_p=0.9, seed=3)
    assert len(props) == 8
    scored = prop.score(PROMPT, dog, state, [p.action for p in props], hist)
    slots = prop.slot_logprobs(PROMPT, dog, state, [p.action for p in props], hist)
    for p, s, sl in zip(props, scored, slots, strict=True):
        assert p.n_slots == n_slots_used(p.action)
        assert math.isclose(p.logp, s, abs_tol=1e-4)
        assert math.isclose(p.logp, float(sl.sum()), abs_tol=1e-4)
        assert math.isclose(p.logp, _manual_logp(prop, dog, state, hist, p.action), abs_tol=1e-4)
    # at temperature 1 with no top-p and no bans, the sampling law is π itself
    plain = prop.propose(PROMPT, dog, state, hist, k=4, temperature=1.0, top_p=1.0, seed=5)
    for p in plain:
        assert math.isclose(p.sample_logp, p.logp, abs_tol=1e-4)


def test_joint_distribution_sums_to_one_and_top_k_is_exact(prop, dog):
    state = dog.states[1]
    everything = all_action_ids(dog.cp.n_edges)
    acts = [ids_to_action(i) for i in everything]
    lp = prop.score(PROMPT, dog, state, acts, dog.actions[:1])
    assert math.isclose(float(np.exp(lp).sum()), 1.0, abs_tol=1e-4)
    order = np.argsort(-lp, kind="stable")[:8]
    got = prop.propose(PROMPT, dog, state, dog.actions[:1], k=8, greedy=True)
    assert [p.action for p in got] == [acts[i] for i in order]
    np.testing.assert_allclose([p.logp for p in got], lp[order], atol=1e-4)


# ----------------------------------------------------------------------------- bans
def test_banned_actions_and_edges_are_never_sampled_and_renormalized_exactly(prop, dog):
    state, hist = dog.states[0], ()
    top = prop.propose(PROMPT, dog, state, hist, k=6, greedy=True)
    banned = [p.action for p in top[:4]]
    banned_edges = [*sorted({p.action.edge for p in top if p.action.edge is not None})[:2], 0]
    props = prop.propose(
        PROMPT,
        dog,
        state,
        hist,
        k=400,
        temperature=1.0,
        top_p=1.0,
        banned_edges=banned_edges,
        banned_actions=banned,
        seed=0,
    )
    assert len(props) == 400
    for p in props:
        assert p.action not in banned
        assert p.action.edge not in banned_edges
    # the law sampled from is π restricted to the allowed actions, renormalized
    everything = [ids_to_action(i) for i in all_action_ids(dog.cp.n_edges)]
    lp = prop.score(PROMPT, dog, state, everything, hist)
    allowed = np.array(
        [a not in banned and a.edge not in banned_edges for a in everything], dtype=bool
    )
    log_z = float(np.log(np.exp(lp[allowed]).sum()))
    for p in props[:50]:
        assert math.isclose(p.sample_logp, p.logp - log_z, abs_tol=1e-4)
    greedy = prop.propose(
        PROMPT, dog, state, hist, k=8, greedy=True, banned_edges=banned_edges, banned_actions=banned
    )
    best = [everything[i] for i in np.argsort(-np.where(allowed, lp, -np.inf), kind="stable")[:8]]
    assert [p.action for p in greedy] == best


def test_heavy_bans_at_high_temperature_never_crash_nor_leak():
    """Random logits that disagree between calls (the ban masses come from one model pass,
    the samples from others), most actions banned, temperatures up to the rollback
    agent's 2.0: sampling never raises, never returns a banned action or edge, and every
    action it returns parses (a sample that reaches a prefix with nothing allowed below it
    is dropped, not drawn from a masked row)."""
    for seed in range(40):
        rng = np.random.default_rng(seed)
        n_edges = 1 + seed % 6
        every = all_action_ids(n_edges)
        keep = rng.random(len(every)) < 0.15
        banned = [a for a, k in zip(every, keep, strict=True) if not k]
        ban_e = torch.zeros(1, n_edges + 2, dtype=torch.bool)
        ban_e[0, rng.choice(n_edges, size=rng.integers(0, n_edges), replace=False)] = True
        model = _StubModel(seed, [0.1, 3.0, 30.0][seed % 3])
        ctx = _stub_context(n_edges, n_edges + 2)
        ids, logp, _ = sample_ids(
            model, ctx, 32, temperature=[1.0, 1.6, 2.0][seed % 3], banned_edges=ban_e, banned=banned
        )
        assert torch.isfinite(logp).all()
        for row in ids.tolist():
            a = ids_to_action(row, n_edges=n_edges)
            assert tuple(row) not in set(banned)
            assert a.edge is None or not bool(ban_e[0, a.edge])


def test_everything_banned_gives_no_proposal(dog):
    prop = tiny_proposer()
    every_edge = list(range(dog.cp.n_edges))
    rest = [
        FoldAction.make("turn_over"),
        FoldAction.make("stop"),
        *(FoldAction.make("rotate", angle=b) for b in ROTATE_BINS),
    ]
    out = prop.propose(
        PROMPT, dog, dog.states[0], k=4, banned_edges=every_edge, banned_actions=rest, seed=0
    )
    assert out == []
    assert (
        prop.propose(
            PROMPT,
            dog,
            dog.states[0],
            k=4,
            greedy=True,
            banned_edges=every_edge,
            banned_actions=rest,
        )
        == []
    )


def test_sampling_is_repeatable_with_a_seed(prop, dog):
    a = prop.propose(PROMPT, dog, dog.states[1], dog.actions[:1], k=8, seed=11)
    b = prop.propose(PROMPT, dog, dog.states[1], dog.actions[:1], k=8, seed=11)
    assert [p.action for p in a] == [p.action for p in b]


# ----------------------------------------------------------------------------- training
def test_tiny_model_overfits_a_handful_of_programs_and_replays_them_greedily(tmp_path):
    from agents.proposer.data import collate, load_examples
    from agents.proposer.decode import slot_logps

    torch.manual_seed(0)
    data = load_examples(tmp_path / "cache", DOGS, workers=1, progress=False)
    prop = tiny_proposer()
    model = prop.model.train()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-2)
    rows = np.arange(len(data))
    prompt = [prop.tokenizer.encode(PROMPT)] * len(rows)
    batch = collate(data, rows, prompt)
    ids = torch.from_numpy(data.action.astype(np.int64))
    for _ in range(300):
        logits, ctx = model(batch, ids)
        loss = -slot_logps(logits, ids, ctx).sum(1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if float(loss.detach()) < 0.01:
            break
    model.eval()
    prop._cache.clear()
    for iid in DOGS:
        inst = get_instance(iid)
        for k, expert in enumerate(inst.expert_actions):
            got = prop.propose(
                PROMPT, inst, inst.states[k], inst.expert_actions[:k], k=1, greedy=True
            )
            assert got[0].action == expert, (iid, k)


def test_training_resumes_to_identical_weights(tmp_path):
    """A run stopped after 3 steps and resumed ends with the weights of a run that never
    stopped (deterministic CPU training)."""
    from agents.proposer.train import train
    from learnkit.checkpoint import load_checkpoint

    base = dict(
        cache_dir=str(tmp_path / "cache"),
        max_instances=8,
        epochs=2,
        batch_size=8,
        d_model=16,
        n_layer=1,
        gnn_layers=1,
        n_head=2,
        val_prompts=0,
        workers=1,
        progress=False,
        log_every=1,
        warmup_steps=2,
    )
    full = train(TrainConfig(**base), tmp_path / "full")
    train(TrainConfig(**base, max_steps=3), tmp_path / "cut")
    again = train(TrainConfig(**base), tmp_path / "cut", resume=True)
    a, meta_a = load_checkpoint(full)
    b, meta_b = load_checkpoint(again)
    assert set(a) == set(b)
    for k in a:
        assert torch.equal(a[k], b[k]), k
    assert meta_a["training"]["steps"] == meta_b["training"]["steps"]
    assert (tmp_path / "full" / "log.csv").exists()
    loaded = Proposer.load(full)
    assert loaded.propose(PROMPT, get_instance(DOG), get_instance(DOG).states[0], k=2, seed=0)


# ----------------------------------------------------------------------------- checkpoints
def test_checkpoint_reloads_to_identical_outputs(tmp_path, dog):
    prop = tiny_proposer(seed=4)
    path = prop.save(tmp_path / "m.safetensors")
    again = Proposer.load(path)
    state, hist = dog.states[2], dog.actions[:2]
    a = prop.propose(PROMPT, dog, state, hist, k=8, seed=2)
    b = again.propose(PROMPT, dog, state, hist, k=8, seed=2)
    assert [(p.action, p.logp) for p in a] == [(p.action, p.logp) for p in b]
    acts = [p.action for p in a]
    np.testing.assert_array_equal(
        prop.score(PROMPT, dog, state, acts, hist), again.score(PROMPT, dog, state, acts, hist)
    )


def test_a_non_safetensors_file_is_refused(tmp_path):
    bad = tmp_path / "evil.safetensors"
    torch.save({"x": torch.zeros(2)}, bad)  # a pickle-based torch file
    (tmp_path / "evil.json").write_text('{"kind": "learn2fold-lm-proposer"}')
    with pytest.raises(CheckpointError):
        Proposer.load(bad)
    pt = tmp_path / "model.pt"
    pt.write_bytes(bad.read_bytes())
    with pytest.raises(CheckpointError):
        Proposer.load(pt)


def test_shipped_checkpoint_loads_with_no_arguments(dog):
    from agents.proposer import load_default

    prop = load_default()
    props = prop.propose(PROMPT, dog, dog.states[0], k=8, seed=0)
    assert len(props) == 8 and all(p.n_slots >= 1 for p in props)


def test_shipped_tokenizer_is_the_training_prompts_vocabulary():
    # ... of the release the shipped checkpoint was trained on (its sidecar says which).
    import json

    from agents.proposer.proposer import DEFAULT_CHECKPOINT
    from fold_env.tasks.release import load_prompts

    sidecar = json.loads(DEFAULT_CHECKPOINT.with_suffix(".json").read_text())
    release = sidecar["training"]["release"]
    shipped = WordTokenizer.load(DEFAULT_CHECKPOINT.parent / "tokenizer.json")
    built = WordTokenizer.build(p.text for p in load_prompts("train", version=release))
    assert shipped.words == built.words
    assert shipped.encode("fold a zorblax")[-1] == 1  # <unk>


def test_constraints_outside_this_cp_are_ignored(prop, dog):
    """A banned edge or action beyond this CP's edges (a planner's stale constraint) is
    harmless; scoring such an action gives a (near) zero probability."""
    far = FoldAction.make("valley", dog.cp.n_edges + 5, "left", "all", 180)
    props = prop.propose(
        PROMPT, dog, dog.states[0], k=4, banned_edges=[10_000], banned_actions=[far], seed=0
    )
    assert len(props) == 4
    assert prop.score(PROMPT, dog, dog.states[0], [far])[0] < -1e8


def _signed(d: np.ndarray, a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Signed distances of points ``q`` to the line through ``a`` along unit ``d``."""
    return d[0] * (q[:, 1] - a[1]) - d[1] * (q[:, 0] - a[0])


def _brute_geometry(nodes, links, edges):
    """edge_geometry's per-frame features (18) by explicit loops over edges and points."""
    from agents.proposer.model import _TOL, _Z, _Z0

    unf = edges[:, _Z].argmax(1) != edges[:, _Z0].argmax(1)
    n_v, n_e = len(nodes), len(links)
    out = np.zeros((n_e, 18))
    for base, cols in ((0, [0, 1]), (9, [2, 3])):
        p = nodes[:, cols].astype(float)
        a, c = p[links[:, 0]], p[links[:, 1]]
        d = (c - a) / np.linalg.norm(c - a, axis=1, keepdims=True)
        mid = (a + c) / 2
        for e in range(n_e):
            cv, cm = _signed(d[e], a[e], p), _signed(d[e], a[e], mid)
            on = (abs(_signed(d[e], a[e], a)) < _TOL) & (abs(_signed(d[e], a[e], c)) < _TOL)
            rank = on[:e].sum()
            out[e, base : base + 9] = [
                (cv > _TOL).sum() / n_v,
                (cv < -_TOL).sum() / n_v,
                (cm > _TOL).sum() / n_e,
                ((cm > _TOL) & unf).sum() / n_e,
                (cm < -_TOL).sum() / n_e,
                ((cm < -_TOL) & unf).sum() / n_e,
                min(on.sum() / 10, 2),
                rank / on.sum(),
                float(rank == 0),
            ]
    return out


def test_edge_geometry_matches_a_brute_force_computation():
    """The derived line features (sides, lines, ranks under the 8 symmetries' orders) equal
    explicit loops, on the dog face and on a folded crane state, batched with padding."""
    from agents.proposer.data import make_batch
    from agents.proposer.features import step_features
    from agents.proposer.model import _SYMMETRIES, edge_geometry

    crane = get_instance("crane/neck=0.43,tail=0.42,head=0.114701/identity")
    dog = get_instance(DOG)
    feats = [step_features(dog, dog.states[2]), step_features(crane, crane.states[6])]
    b = make_batch(
        [f.nodes for f in feats],
        [f.edges for f in feats],
        [f.links for f in feats],
        np.stack([f.glob for f in feats]),
        np.array([f.prev for f in feats]),
        [[2], [3]],
    )
    got = edge_geometry(b).numpy()
    for i, f in enumerate(feats):
        n_e = len(f.links)
        np.testing.assert_allclose(
            got[i, :n_e, :18], _brute_geometry(f.nodes, f.links, f.edges), atol=1e-6
        )
        assert not got[i, n_e:].any()  # padding edges stay zero
        p, links = f.nodes.astype(float), f.links
        fold = p[:, 2:4]
        a, c = fold[links[:, 0]], fold[links[:, 1]]
        d = (c - a) / np.linalg.norm(c - a, axis=1, keepdims=True)
        for s, (swap, sx, sy) in enumerate(_SYMMETRIES):
            x, y = (p[:, 1], p[:, 0]) if swap else (p[:, 0], p[:, 1])
            order = np.lexsort((np.round(sy * y, 6), np.round(sx * x, 6)))
            rank_v = np.empty(len(p), int)
            rank_v[order] = np.arange(len(p))
            key = np.minimum(rank_v[links[:, 0]], rank_v[links[:, 1]]) * len(p) + np.maximum(
                rank_v[links[:, 0]], rank_v[links[:, 1]]
            )
            for e in range(n_e):
                on = np.nonzero(
                    (abs(_signed(d[e], a[e], a)) < 1e-5) & (abs(_signed(d[e], a[e], c)) < 1e-5)
                )[0]
                assert got[i, e, 18 + s] == float(key[e] == key[on].min())
                assert abs(got[i, e, 26 + s] - (key[on] < key[e]).sum() / len(on)) < 1e-6
                assert got[i, e, 34 + s] == float(rank_v[links[e, 0]] > rank_v[links[e, 1]])


def test_resume_without_a_stopped_run_is_a_clean_error(tmp_path, capsys):
    from agents.proposer.train import train_main

    assert train_main(None, ["progress=false"], str(tmp_path / "nothing"), True) == 2
    assert "nothing to resume" in capsys.readouterr().err


def test_the_context_cache_is_keyed_by_the_state_s_content(prop, dog):
    """An equal state reached again (the planner's imagined next state, then the env's real
    one) reuses the encoded context; another step count or last action does not."""
    from fold_env.sim.level0 import Level0Sim

    sim = Level0Sim()
    a = dog.actions[2]
    s1 = sim.step(dog.cp, dog.states[2], a).next_state
    s2 = sim.step(dog.cp, dog.states[2], a).next_state
    assert s1 is not s2 and s1.key == s2.key
    hist = list(dog.actions[:3])
    ctx = prop.encode(PROMPT, dog, s1, hist)
    assert prop.encode(PROMPT, dog, s2, hist) is ctx
    assert prop.encode(PROMPT, dog, s2, hist[:2]) is not ctx
    assert prop.encode(PROMPT, dog, s2.evolve(t=s2.t + 1), hist) is not ctx


def test_top8_equiv_counts_an_action_that_reaches_the_expert_s_next_state(dog):
    # Another seed edge on the expert fold's line moves the same paper: equivalent; a fold
    # elsewhere, and anything but stop where the expert stops, are not.
    from agents.proposer.evaluate import _ExpertStates

    experts = _ExpertStates()
    a = dog.actions[0]
    changed = np.flatnonzero(dog.states[1].alpha != dog.states[0].alpha).tolist()
    others = [e for e in changed if e != a.edge]
    assert others
    same_line = [
        action_to_ids(FoldAction.make(a.op.value, e, side, a.scope.value, a.angle))
        for e in others
        for side in ("left", "right")
    ]
    assert experts.equivalent(dog.id, 0, same_line)
    assert not experts.equivalent(dog.id, 0, [action_to_ids(dog.actions[1])])
    stop = action_to_ids(FoldAction.make("stop"))
    assert not experts.equivalent(dog.id, len(dog.actions), [stop])
