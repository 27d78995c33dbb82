"""The prompted-LLM baseline against a local stub of an OpenAI-compatible endpoint
(http.server on 127.0.0.1, started here; never the network): well-formed and malformed
replies, timeouts, HTTP 500 and 401 are each a counted invalid step, never a crash; the
API key never appears in logs, traces, episodes.jsonl or summaries."""

from __future__ import annotations

import json
import logging
import socket
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from agents.evaluation.episode import rollout
from agents.evaluation.harness import EvalConfig, benchmark_task, evaluate
from agents.llm.agent import LLMAgent, LLMConfig, make_llm
from agents.llm.client import ChatClient, LLMError
from agents.llm.prompt import build_messages, describe_cp, example_programs, parse_action
from fold_env.sim.actions import ActionParseError, FoldAction, Op
from fold_env.tasks import list_instances
from fold_env.tasks.suite import instance_split

KEY = "sk-test-5f3b9c1d7e2a40aa-DO-NOT-LEAK"
ENV = "L2F_LLM_API_KEY_TEST"
STOP = '{"op": "stop", "edge": null, "side": null, "scope": null, "angle": null}'
VALLEY = '{"op": "valley", "edge": 5, "side": "left", "scope": "all", "angle": 180}'


class Stub(ThreadingHTTPServer):
    """Answers POST /v1/chat/completions from a script of replies (repeating the last).

    A reply is the assistant's text, or ``("status", code)``, ``("sleep", seconds)``,
    ``("raw", body bytes)``, ``("echo_key", text)`` (the Authorization header, then text).
    401 whenever the bearer token is not :data:`KEY`."""

    daemon_threads = True

    def __init__(self) -> None:
        super().__init__(("127.0.0.1", 0), Handler)
        self.replies: list = [STOP]
        self.requests: list[dict] = []

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server_address[1]}/v1"


class Handler(BaseHTTPRequestHandler):
    server: Stub

    def log_message(self, *args) -> None:  # quiet
        pass

    def do_POST(self) -> None:
        n = int(self.headers.get("Content-Length", 0))
        body = json.loads(self.rfile.read(n))
        auth = self.headers.get("Authorization", "")
        srv = self.server
        srv.requests.append({"path": self.path, "auth": auth, "body": body})
        reply = srv.replies[min(len(srv.requests) - 1, len(srv.replies) - 1)]
        if auth != f"Bearer {KEY}":
            reply = ("status", 401)
        if isinstance(reply, tuple) and reply[0] == "sleep":
            time.sleep(reply[1])
            reply = STOP
        if isinstance(reply, tuple) and reply[0] == "status":
            self.send_response(reply[1])
            self.send_header("Content-Length", "0")
            self.end_headers()
            return
        if isinstance(reply, tuple) and reply[0] == "raw":
            data = reply[1]
        else:
            if isinstance(reply, tuple) and reply[0] == "echo_key":
                reply = f"{auth} {reply[1]}"
            doc = {"model": body["model"], "choices": [{"message": {"content": reply}}]}
            data = json.dumps(doc).encode()
        try:
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)
        except (BrokenPipeError, ConnectionResetError):  # the client timed out and left
            pass


@pytest.fixture()
def stub(monkeypatch: pytest.MonkeyPatch) -> Iterator[Stub]:
    monkeypatch.setenv(ENV, KEY)
    srv = Stub()
    thread = threading.Thread(target=srv.serve_forever, args=(0.05,), daemon=True)
    thread.start()
    yield srv
    srv.shutdown()
    srv.server_close()


@pytest.fixture(scope="module")
def task():
    return benchmark_task(list_instances(category="dog_face", split="val")[0])


def client(stub: Stub, **kw) -> ChatClient:
    kw = {"api_key_env": ENV, "timeout_s": 2.0, "retries": 0, "backoff_s": 0.0, **kw}
    return ChatClient(stub.url, "stub-model", **kw)


def agent(stub: Stub, **kw) -> LLMAgent:
    cfg = LLMConfig(url=stub.url, model="stub-model", api_key_env=ENV, n_examples=1)
    return LLMAgent(cfg, client(stub, **kw))


# ----------------------------------------------------------------------------- client
def test_a_well_formed_reply_and_the_request(stub: Stub) -> None:
    stub.replies = [VALLEY]
    reply = client(stub).chat([{"role": "user", "content": "hi"}], temperature=0.3, seed=7)
    assert reply.content == VALLEY and reply.model == "stub-model" and reply.attempts == 1
    (req,) = stub.requests
    assert req["path"] == "/v1/chat/completions"
    assert req["auth"] == f"Bearer {KEY}"
    assert req["body"]["model"] == "stub-model" and req["body"]["seed"] == 7
    assert req["body"]["messages"] == [{"role": "user", "content": "hi"}]


@pytest.mark.parametrize(
    ("reply", "kind", "status"),
    [
        (("status", 500), "http", 500),
        (("raw", b"<html>busy</html>"), "bad_response", None),
        (("raw", b'{"choices": []}'), "bad_response", None),
        (("raw", b'{"choices": [{"message": {"content": 3}}]}'), "bad_response", None),
    ],
)
def test_server_failures_are_typed_errors(stub: Stub, reply, kind, status) -> None:
    stub.replies = [reply]
    with pytest.raises(LLMError) as info:
        client(stub).chat([{"role": "user", "content": "hi"}])
    assert (info.value.kind, info.value.status) == (kind, status)
    assert KEY not in str(info.value)


def test_a_wrong_key_is_a_401(stub: Stub, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV, "sk-wrong")
    with pytest.raises(LLMError) as info:
        client(stub).chat([{"role": "user", "content": "hi"}])
    assert (info.value.kind, info.value.status) == ("http", 401)
    assert "sk-wrong" not in str(info.value)


def test_a_timeout_and_a_retry(stub: Stub) -> None:
    stub.replies = [("sleep", 1.5)]
    t0 = time.perf_counter()
    with pytest.raises(LLMError) as info:
        client(stub, timeout_s=0.3).chat([{"role": "user", "content": "hi"}])
    assert info.value.kind == "timeout" and time.perf_counter() - t0 < 1.4
    stub.requests.clear()
    stub.replies = [("status", 500), VALLEY]  # transient: the retry gets the answer
    reply = client(stub, retries=1).chat([{"role": "user", "content": "hi"}])
    assert reply.content == VALLEY and reply.attempts == 2


def test_nothing_listening_is_a_connection_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV, KEY)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    c = ChatClient(f"http://127.0.0.1:{port}/v1", "m", api_key_env=ENV, retries=0, timeout_s=2)
    with pytest.raises(LLMError) as info:
        c.chat([{"role": "user", "content": "hi"}])
    assert info.value.kind == "connection" and KEY not in str(info.value)
    assert KEY not in repr(c)


# ----------------------------------------------------------------------------- parsing
def test_the_reply_parser() -> None:
    assert parse_action(VALLEY, 20) == FoldAction.make("valley", 5, "left", "all", 180.0)
    fenced = f"Sure! Next:\n```json\n{VALLEY}\n```"
    assert parse_action(fenced, 20).edge == 5
    assert parse_action("{not json} then " + STOP, 20).op is Op.STOP
    bad = [
        "",
        "I would fold it in half.",
        '{"op": "valley", "edge": 5}',  # missing slots
        '{"op": "valley", "edge": 99, "side": "left", "scope": "all", "angle": 180}',  # no e99
        '{"op": "fly", "edge": null, "side": null, "scope": null, "angle": null}',
        VALLEY[:-1] + ', "why": "looks right"}',  # off the schema
    ]
    for text in bad:
        with pytest.raises(ActionParseError):
            parse_action(text, 20)


def test_the_prompt_is_bounded_and_describes_the_state(task) -> None:
    text = describe_cp(task, task.start)
    assert text.count("\n") + 1 == task.cp.n_edges and "cp=B" in text and "now=" in text
    examples = example_programs("dog_face", 2)
    assert len(examples) == 2 and all(instance_split(ex) == "train" for ex, _ in examples)
    assert all("Program:" in body and '"op": "stop"' in body for _, body in examples)
    msgs, info = build_messages(task, "Fold a dog face.", task.start, [], examples=examples)
    assert [m["role"] for m in msgs] == ["system", "user"]
    assert '"op"' in msgs[0]["content"] and "Fold a dog face." in msgs[1]["content"]
    assert info["examples"] == [ex for ex, _ in examples]
    small, info = build_messages(task, "Fold.", task.start, [], examples=examples, max_chars=600)
    assert len(small[1]["content"]) <= 600 and info["examples"] == []
    assert info["edges_listed"] < task.cp.n_edges and "more edges not listed" in small[1]["content"]


# ----------------------------------------------------------------------------- agent
def test_every_failure_is_a_counted_invalid_step_never_a_crash(stub: Stub, task) -> None:
    stub.replies = [
        "I would fold it in half.",  # no JSON
        '{"op": "valley", "edge": 5}',  # wrong schema
        ("status", 500),
        ("raw", b"not json"),
        ("sleep", 1.0),  # longer than the client's timeout
        VALLEY,
        STOP,
    ]
    ro = rollout(agent(stub, timeout_s=0.3), task, "Fold a dog face.", seed=0, max_steps=10)
    assert ro.actions[:5] == [None] * 5
    assert ro.reasons[:5] == ["bad_token"] * 5 and ro.valid[:5] == [False] * 5
    kinds = [t["llm_error"] for t in ro.traces[:5]]
    assert kinds == ["parse", "parse", "http", "bad_response", "timeout"]
    assert ro.traces[2]["status"] == 500
    assert ro.actions[-1].op is Op.STOP and len(ro.actions) == 7
    # the model is told what became of its earlier proposals
    last_prompt = stub.requests[-1]["body"]["messages"][1]["content"]
    assert "not an action" in last_prompt and '"edge": 5' in last_prompt


def test_the_factory_needs_a_url_and_a_model() -> None:
    with pytest.raises(ValueError, match="--llm-url"):
        make_llm({})
    got = make_llm({"llm_url": "http://127.0.0.1:9/v1", "llm_model": "m"})
    assert got.client.model == "m" and got.client.host == "127.0.0.1"


def test_the_key_never_appears_in_logs_traces_episodes_or_summaries(
    stub: Stub, tmp_path: Path, capfd: pytest.CaptureFixture[str], caplog, monkeypatch
) -> None:
    monkeypatch.setenv("L2F_LLM_API_KEY", KEY)  # the method's default variable
    caplog.set_level(logging.DEBUG)
    # a server that echoes the Authorization header back, then fails in every way
    stub.replies = [
        ("echo_key", VALLEY),
        ("echo_key", "no action here"),
        ("echo_key", '{"op": "' + KEY + '"}'),
        ("status", 500),
        ("status", 500),
        ("echo_key", STOP),
    ]
    options = {"llm_url": stub.url, "llm_model": "stub-model"}
    out = tmp_path / "run"
    summary = evaluate(EvalConfig("llm", "val", runs=1, limit=1, options=options), out)
    assert summary["meta"]["episodes"] == 1
    assert all(r["auth"] == f"Bearer {KEY}" for r in stub.requests)  # it was sent, in the header
    files = [p for p in out.rglob("*") if p.is_file()]
    assert {"episodes.jsonl", "summary.json", "summary.md", "summary.csv", "config.json"} <= {
        p.name for p in files
    }
    for p in files:
        assert KEY.encode() not in p.read_bytes(), p.name
    (episode,) = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert "bad_token" in episode["reasons"] and None in episode["actions"]
    assert "***" in json.dumps(episode["trace"])  # the echoed key, redacted
    captured = capfd.readouterr()
    assert KEY not in captured.out and KEY not in captured.err
    assert KEY not in caplog.text


def test_no_action_on_a_live_env_is_the_env_s_bad_token(stub: Stub) -> None:
    import gymnasium as gym

    import fold_env  # noqa: F401
    from agents.base import act_on_env

    stub.replies = ["no JSON in this reply"]
    env = gym.make("Origami-v0", task="dog_face")
    env.reset(seed=0)
    a = agent(stub)
    a.reset(env.unwrapped.task, "Fold a dog face.", 0)
    vec, decision = act_on_env(a, env)
    assert decision.action is None and decision.trace["llm_error"] == "parse"
    _, _, term, _, info = env.step(vec)
    assert info["reason"] == "bad_token" and not info["valid"] and not term
