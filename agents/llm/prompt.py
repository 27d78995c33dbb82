"""The prompted LLM's messages: the task, the action schema, in-context examples, the state.

* **system** — what the paper is, the ops, the JSON action schema of SPEC §3
  (``{"op", "edge", "side", "scope", "angle"}``, ``null`` for unused slots) and the rule
  "reply with one JSON object";
* **examples** — a few training instances (by default of the task's own category, from the
  ``train`` split only): each one's prompt, its crease pattern and its expert token
  program, one JSON action per line;
* **the episode** — the goal prompt, the crease pattern as text (every edge with its
  endpoints in paper coordinates, its CP label z₀ and its current label z ∈ {M, V, F, U,
  B}), the view (turned over, rotation), and the actions proposed so far with what became
  of them (accepted, or rejected: the state did not change).

Bounded: the user message is at most ``max_chars`` characters. Examples are dropped first
(the last one first), then the current CP's edge list is cut (the note says how many
edges were left out).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np

from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import ANGLE_BINS, ROTATE_BINS, ActionParseError, FoldAction, Op
from fold_env.sim.state import FoldState

__all__ = ["build_messages", "describe_cp", "example_programs", "parse_action", "system_message"]

_OPS = {
    "valley": "fold the chosen side towards you along the seed crease's line",
    "mountain": "fold the chosen side away from you along the seed crease's line",
    "inside_reverse": "reverse-fold a two-layer flap inside itself along the seed line",
    "outside_reverse": "reverse-fold a two-layer flap around itself along the seed line",
    "squash": "open a flap and flatten it symmetrically about the seed crease",
    "petal": "lift a flap along the seed crease and flatten its sides inwards",
    "rabbit_ear": "fold a triangular flap over with three creases meeting at a point",
    "sink": "push a closed point inside along the seed line",
    "collapse": "fold several precreased creases at once (the seed and what completes it)",
    "precrease": "fold and unfold the seed line, leaving a crease (no angle change)",
    "unfold": "return the creases of an earlier fold through the seed to flat",
    "turn_over": "turn the model over (no edge)",
    "rotate": "rotate the model in the viewing plane by angle (45 ... 315)",
    "stop": "the model is finished (no other slot)",
}


def system_message() -> str:
    """The fixed instructions: the ops, the schema and the reply format."""
    ops = "\n".join(f"- {op}: {what}" for op, what in _OPS.items())
    angles = ", ".join(f"{a:g}" for a in ANGLE_BINS)
    return (
        "You fold origami on a crease pattern (CP) of a unit square, one action at a time. "
        "Every action is one JSON object with exactly these keys:\n"
        '{"op": OP, "edge": EDGE, "side": "left" | "right", "scope": "all" | "flap", '
        '"angle": ANGLE}\n'
        "EDGE is the index of a CP edge (its seed crease; boundary edges B are never seeds). "
        '"side" is the side of the directed edge (from its first to its second endpoint) '
        'that moves; "scope" is "all" layers on that side or only the seed\'s "flap". '
        f"ANGLE is one of {angles} (180 = folded flat); rotate takes "
        f"{', '.join(f'{a:g}' for a in ROTATE_BINS)}. "
        "Slots an op does not use are null: turn_over and stop use none, rotate only angle, "
        "and inside_reverse, outside_reverse, squash, petal, rabbit_ear, sink, collapse and "
        "unfold take no angle.\n"
        f"Ops:\n{ops}\n"
        "Labels: M mountain, V valley, F flat crease (precreased), U unfolded, B boundary. "
        "Reply with the next action only: one JSON object, no other text."
    )


def _label(z: Any) -> str:
    return str(z) if str(z) in ("M", "V", "F", "U", "B") else "U"


def describe_cp(task: EnvTask, state: FoldState | None, max_edges: int | None = None) -> str:
    """The CP as text: one line per edge ``e<i> (x0,y0)-(x1,y1) cp=<z0> [now=<z>]``
    (at most ``max_edges`` lines, the rest counted)."""
    cp = task.cp
    xy = np.asarray(cp.vertices_coords, dtype=float)[:, :2]
    z0 = np.where(np.asarray(cp.edges_is_boundary), "B", cp.edges_assignment)
    z = None if state is None else state.z
    n = cp.n_edges if max_edges is None else min(cp.n_edges, max_edges)
    lines = []
    for e in range(n):
        u, v = (int(i) for i in cp.edges_vertices[e])
        line = f"e{e} ({xy[u, 0]:.4g},{xy[u, 1]:.4g})-({xy[v, 0]:.4g},{xy[v, 1]:.4g}) cp={_label(z0[e])}"
        if z is not None:
            line += f" now={_label(z[e])}"
        lines.append(line)
    if n < cp.n_edges:
        lines.append(f"... ({cp.n_edges - n} more edges not listed)")
    return "\n".join(lines)


@cache
def _train_prompts() -> dict[str, str]:
    from fold_env.tasks.release import load_prompts

    out: dict[str, str] = {}
    for p in load_prompts("train"):
        out.setdefault(p.instance, p.text)
    return out


@cache
def example_programs(category: str | None, n: int) -> tuple[tuple[str, str], ...]:
    """``n`` in-context examples from the ``train`` split (of ``category``, or of any
    category when None), spread over its settings: (label, text) pairs, where text holds
    the prompt, the CP and the expert program. Cached per process."""
    from agents.evaluation.harness import benchmark_task
    from fold_env.tasks import list_instances

    if n <= 0:
        return ()
    ids = list_instances(split="train", category=category) if category else []
    if not ids:
        ids = list_instances(split="train", category="dog_face")
    prompts = _train_prompts()
    ids = [i for i in ids if i.endswith("/identity") and i in prompts] or ids
    picks = [ids[round(k * (len(ids) - 1) / max(1, n - 1))] for k in range(min(n, len(ids)))]
    out = []
    for iid in dict.fromkeys(picks):
        task = benchmark_task(iid)
        program = "\n".join(a.to_json() for a in task.expert_actions or ())
        text = (
            f"Goal: {prompts.get(iid, task.category)}\n"
            f"Crease pattern ({task.cp.n_edges} edges):\n{describe_cp(task, None)}\n"
            f"Program:\n{program}"
        )
        out.append((iid, text))
    return tuple(out)


def _history_text(history: Sequence[tuple[str, str]]) -> str:
    if not history:
        return "Actions so far: none (the paper is unfolded)."
    rows = [f"{k + 1}. {text} -> {outcome}" for k, (text, outcome) in enumerate(history)]
    return "Actions so far:\n" + "\n".join(rows)


def build_messages(
    task: EnvTask,
    goal: str,
    state: FoldState,
    history: Sequence[tuple[str, str]],
    *,
    examples: Sequence[tuple[str, str]] = (),
    max_chars: int = 24_000,
) -> tuple[list[dict[str, str]], dict[str, Any]]:
    """The chat messages for one step and what went into them (examples kept, edges
    listed, characters). ``history``: (action text or reply excerpt, outcome) pairs."""
    view = f"View: {'turned over' if state.flipped else 'front up'}, rotated {state.psi * 45}°."
    head = "Here is your task.\n"
    tail = f"\n{view}\n{_history_text(history)}\nGoal: {goal}\nYour next action (one JSON object):"

    def body(exs: Sequence[tuple[str, str]], max_edges: int | None) -> str:
        parts = [f"Example {k + 1}:\n{text}" for k, (_, text) in enumerate(exs)]
        intro = (
            ("Worked examples from training:\n\n" + "\n\n".join(parts) + "\n\n") if parts else ""
        )
        cp_text = describe_cp(task, state, max_edges)
        return (
            f"{intro}{head}Goal: {goal}\nCrease pattern ({task.cp.n_edges} edges, labels now):\n"
            f"{cp_text}{tail}"
        )

    kept = list(examples)
    text = body(kept, None)
    while len(text) > max_chars and kept:
        kept.pop()
        text = body(kept, None)
    n_edges = task.cp.n_edges
    if len(text) > max_chars:  # cut the edge list: binary search on the number listed
        lo, hi = 0, n_edges
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if len(body(kept, mid)) <= max_chars:
                lo = mid
            else:
                hi = mid - 1
        n_edges = lo
        text = body(kept, n_edges)[:max_chars]
    messages = [
        {"role": "system", "content": system_message()},
        {"role": "user", "content": text},
    ]
    info = {"examples": [label for label, _ in kept], "edges_listed": n_edges, "chars": len(text)}
    return messages, info


def parse_action(reply: str, n_edges: int) -> FoldAction:
    """The action in a reply: the first JSON object in it (a code fence or words around
    it are tolerated), checked against the schema and this CP (``ActionParseError``)."""
    if not isinstance(reply, str) or not reply.strip():
        raise ActionParseError("the reply is empty")
    decoder = json.JSONDecoder()
    start = reply.find("{")
    while start != -1:
        try:
            obj, _ = decoder.raw_decode(reply, start)
        except json.JSONDecodeError:
            start = reply.find("{", start + 1)
            continue
        if isinstance(obj, dict):
            return FoldAction.from_dict(obj, n_edges=n_edges)
        start = reply.find("{", start + 1)
    raise ActionParseError("the reply holds no JSON object")


def action_outcome(before: FoldState, after: FoldState, action: FoldAction | None) -> str:
    """What became of the previous proposal, seen from the state the harness shows next."""
    if action is None:
        return "not an action (rejected)"
    if action.op is Op.STOP:
        return "stop"
    return "accepted" if after.key != before.key else "rejected (nothing changed)"
