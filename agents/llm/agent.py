"""The prompted-LLM baseline as a harness agent: one chat call per step.

At each state the agent builds the messages (:mod:`.prompt`: schema, in-context examples
from ``train``, the CP and its labels as text, its own earlier proposals and whether the
state changed after each), calls the endpoint (:mod:`.client`) and parses the reply as
one JSON action. It does not consult Level-0: what it proposes is what the harness
checks. Anything that yields no action — a timeout, a connection error, an HTTP error
(401, 429, 500, ...), a body that is not a chat completion, a reply with no JSON object, a
JSON object off the schema or naming an edge this CP lacks — is returned as
``Decision(None, {"llm_error": kind, "parse_error": message, ...})``: the harness counts
an invalid step with reason ``bad_token`` and the episode goes on. Nothing raises.

The trace of every step: the model's reply (the first ``reply_chars`` characters, with
the API key redacted should a server echo it), the call's milliseconds and attempts, the
prompt's size and the examples used. The key itself is never in a trace (see
:mod:`.client`). Constants: ``configs/llm.yaml``; URL and model also from the harness's
``--llm-url`` / ``--llm-model``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import ActionParseError, FoldAction
from fold_env.sim.state import FoldState

from ..base import Decision
from .client import DEFAULT_KEY_ENV, ChatClient, LLMError
from .prompt import action_outcome, build_messages, example_programs, parse_action

__all__ = ["DEFAULT_CONFIG", "LLMAgent", "LLMConfig", "make_llm"]

DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "llm.yaml"


@dataclass(frozen=True)
class LLMConfig:
    """The LLM baseline's settings (``configs/llm.yaml``)."""

    url: str = ""
    model: str = ""
    api_key_env: str = DEFAULT_KEY_ENV
    timeout_s: float = 60.0
    retries: int = 1
    backoff_s: float = 2.0
    temperature: float = 0.2
    max_tokens: int = 256
    n_examples: int = 2
    examples_from: str = "same_category"  # same_category | any
    max_prompt_chars: int = 24_000
    max_history: int = 16
    reply_chars: int = 300

    def __post_init__(self) -> None:
        if self.examples_from not in ("same_category", "any"):
            raise ValueError("examples_from must be 'same_category' or 'any'")
        if self.max_prompt_chars < 1000 or self.n_examples < 0 or self.max_history < 0:
            raise ValueError("max_prompt_chars ≥ 1000, n_examples and max_history ≥ 0")


class LLMAgent:
    """A prompted chat model as an :class:`~agents.base.Agent` (see the module docstring)."""

    name = "llm"

    def __init__(self, config: LLMConfig, client: ChatClient | None = None) -> None:
        self.config = config
        self.client = client or ChatClient(
            config.url,
            config.model,
            api_key_env=config.api_key_env,
            timeout_s=config.timeout_s,
            retries=config.retries,
            backoff_s=config.backoff_s,
        )
        self._task: EnvTask | None = None
        self._goal = ""
        self._seed = 0
        self._history: list[tuple[str, str]] = []
        self._last: tuple[FoldState, FoldAction | None, str] | None = None

    def reset(self, task: EnvTask, prompt: str, seed: int) -> None:
        self._task, self._goal, self._seed = task, prompt, int(seed)
        self._history, self._last = [], None

    def act(self, state: FoldState) -> Decision:
        task = self._task
        if task is None:
            raise RuntimeError("LLMAgent.act before reset")
        c = self.config
        if self._last is not None:  # what became of the previous proposal
            before, action, text = self._last
            self._history.append((text, action_outcome(before, state, action)))
        step = len(self._history)
        category = task.category if c.examples_from == "same_category" else None
        examples = example_programs(category, c.n_examples)
        messages, info = build_messages(
            task,
            self._goal,
            state,
            self._history[-c.max_history :] if c.max_history else [],
            examples=examples,
            max_chars=c.max_prompt_chars,
        )
        trace: dict[str, Any] = {"step": step, "prompt": info}
        try:
            reply = self.client.chat(
                messages,
                temperature=c.temperature,
                max_tokens=c.max_tokens,
                seed=self._call_seed(step),
            )
        except LLMError as exc:
            trace.update(llm_error=exc.kind, parse_error=self.client.redact(str(exc)))
            if exc.status is not None:
                trace["status"] = exc.status
            return self._no_action(state, trace, f"(no reply: {exc.kind})")
        excerpt = self.client.redact(reply.content)[: c.reply_chars]
        trace.update(reply=excerpt, ms=reply.ms, attempts=reply.attempts)
        if reply.usage:
            trace["usage"] = {k: v for k, v in reply.usage.items() if isinstance(v, int)}
        try:
            action = parse_action(reply.content, task.cp.n_edges)
        except ActionParseError as exc:
            trace.update(llm_error="parse", parse_error=self.client.redact(str(exc)))
            return self._no_action(state, trace, f"(unparseable reply: {excerpt[:80]!r})")
        self._last = (state, action, action.to_json())
        return Decision(action, trace)

    def _no_action(self, state: FoldState, trace: dict[str, Any], text: str) -> Decision:
        self._last = (state, None, text)
        return Decision(None, trace)

    def _call_seed(self, step: int) -> int:
        h = hashlib.sha256(f"{self._seed}:{step}".encode()).digest()
        return int.from_bytes(h[:4], "big") & 0x7FFFFFFF


def make_llm(options: dict[str, Any] | None = None, *, config_path: Any = None) -> LLMAgent:
    """The LLM baseline from ``configs/llm.yaml`` with the harness's ``llm_url`` /
    ``llm_model`` options (``ValueError`` when either is missing)."""
    from learnkit.config import load_config

    options = options or {}
    path = config_path or (DEFAULT_CONFIG if DEFAULT_CONFIG.exists() else None)
    over = {k: options[f"llm_{k}"] for k in ("url", "model") if options.get(f"llm_{k}")}
    cfg = load_config(LLMConfig, path, over)
    if not cfg.url or not cfg.model:
        raise ValueError(
            "the llm method needs an endpoint and a model: learn2fold eval --method llm "
            "--llm-url URL --llm-model NAME (the API key from the environment variable "
            f"{cfg.api_key_env})"
        )
    return LLMAgent(cfg)
