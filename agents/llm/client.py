"""A minimal client for OpenAI-compatible chat endpoints (standard library only).

``ChatClient(url, model).chat(messages)`` POSTs ``{"model", "messages", "temperature",
"max_tokens", "seed"}`` to ``<url>/chat/completions`` (or to ``url`` itself when it already
ends so) and returns the first choice's message text. Every failure is a
:class:`LLMError` with a ``kind`` the agent records: ``timeout``, ``connection``,
``http`` (with the status: 401, 429, 500, ...) or ``bad_response`` (not JSON, no
``choices``, no text, too large). Transient failures (timeouts, connection errors, 429 and
5xx) are retried ``retries`` times, ``backoff_s`` apart.

**The API key** comes only from the environment variable named ``api_key_env`` (default
``L2F_LLM_API_KEY``), is sent only in the ``Authorization`` header, and is never part of a
message, a ``repr``, an exception or a returned text: :meth:`ChatClient.redact` replaces it
(should a server echo it back) in everything the client hands out. The client logs
nothing. Requests to a loopback address never go through a proxy.
"""

from __future__ import annotations

import ipaddress
import json
import os
import time
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass
from http.client import HTTPException
from typing import Any

__all__ = ["DEFAULT_KEY_ENV", "ChatClient", "ChatReply", "LLMError"]

DEFAULT_KEY_ENV = "L2F_LLM_API_KEY"
#: The largest response body read (bytes); a larger one is a ``bad_response``.
MAX_RESPONSE_BYTES = 4 << 20
_REDACTED = "***"


class LLMError(Exception):
    """A chat call that produced no text: ``kind`` (timeout, connection, http,
    bad_response), the HTTP ``status`` where there was one, and a message that never holds
    the API key."""

    def __init__(self, kind: str, message: str, status: int | None = None) -> None:
        self.kind, self.status = kind, status
        super().__init__(message)


@dataclass(frozen=True)
class ChatReply:
    """The first choice's text, with what the server said about the call."""

    content: str
    model: str | None
    usage: dict[str, Any] | None
    ms: float
    attempts: int


def _endpoint(url: str) -> str:
    parts = urllib.parse.urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.netloc:
        raise ValueError("the LLM URL must be an http:// or https:// URL")
    path = parts.path.rstrip("/")
    if not path.endswith("/chat/completions"):
        path += "/chat/completions"
    return urllib.parse.urlunsplit((parts.scheme, parts.netloc, path, parts.query, ""))


def _is_loopback(host: str | None) -> bool:
    if not host:
        return False
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class ChatClient:
    """An OpenAI-compatible chat endpoint (see the module docstring)."""

    def __init__(
        self,
        url: str,
        model: str,
        *,
        api_key_env: str = DEFAULT_KEY_ENV,
        timeout_s: float = 60.0,
        retries: int = 1,
        backoff_s: float = 2.0,
    ) -> None:
        if not model:
            raise ValueError("the LLM model name must not be empty")
        self.url = _endpoint(url)
        parts = urllib.parse.urlsplit(self.url)
        self.host = parts.hostname or ""
        self.model = model
        self.timeout_s = float(timeout_s)
        self.retries = max(0, int(retries))
        self.backoff_s = float(backoff_s)
        self.api_key_env = api_key_env
        self._key = os.environ.get(api_key_env) or None
        handlers = [urllib.request.ProxyHandler({})] if _is_loopback(parts.hostname) else []
        self._opener = urllib.request.build_opener(*handlers)

    def __repr__(self) -> str:
        key = f"from ${self.api_key_env}" if self._key else "none"
        return f"ChatClient(url={self.host!r}, model={self.model!r}, key={key})"

    @property
    def has_key(self) -> bool:
        return self._key is not None

    def redact(self, text: str) -> str:
        """``text`` with every occurrence of the API key replaced."""
        if self._key and self._key in text:
            return text.replace(self._key, _REDACTED)
        return text

    def chat(
        self,
        messages: list[dict[str, str]],
        *,
        temperature: float = 0.0,
        max_tokens: int = 256,
        seed: int | None = None,
    ) -> ChatReply:
        """The first choice's text (``LLMError`` on any failure, after the retries)."""
        body: dict[str, Any] = {
            "model": self.model,
            "messages": messages,
            "temperature": temperature,
            "max_tokens": max_tokens,
        }
        if seed is not None:
            body["seed"] = int(seed)
        data = json.dumps(body).encode("utf-8")
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        if self._key:
            headers["Authorization"] = f"Bearer {self._key}"
        t0 = time.perf_counter()
        error: LLMError | None = None
        for attempt in range(1, self.retries + 2):
            req = urllib.request.Request(self.url, data=data, headers=headers, method="POST")
            try:
                raw = self._post(req)
            except LLMError as exc:
                error = exc
                transient = exc.kind in ("timeout", "connection") or (
                    exc.status is not None and (exc.status == 429 or exc.status >= 500)
                )
                if not transient or attempt > self.retries:
                    break
                time.sleep(self.backoff_s)
                continue
            content, model, usage = self._parse(raw)
            ms = 1e3 * (time.perf_counter() - t0)
            return ChatReply(content, model, usage, round(ms, 1), attempt)
        assert error is not None
        raise error

    # ------------------------------------------------------------------ internals
    def _post(self, req: urllib.request.Request) -> bytes:
        where = f"the LLM endpoint at {self.host}"
        try:
            with self._opener.open(req, timeout=self.timeout_s) as resp:
                raw = resp.read(MAX_RESPONSE_BYTES + 1)
        except urllib.error.HTTPError as exc:
            status = int(exc.code)
            exc.close()
            raise LLMError("http", f"HTTP {status} from {where}", status) from None
        except urllib.error.URLError as exc:
            if isinstance(exc.reason, TimeoutError):
                raise LLMError(
                    "timeout", f"no answer from {where} in {self.timeout_s:g} s"
                ) from None
            reason = self.redact(str(exc.reason))
            raise LLMError("connection", f"cannot reach {where} ({reason})") from None
        except TimeoutError:  # socket.timeout is TimeoutError
            raise LLMError("timeout", f"no answer from {where} in {self.timeout_s:g} s") from None
        except (HTTPException, OSError) as exc:
            reason = self.redact(type(exc).__name__)
            raise LLMError("connection", f"the connection to {where} failed ({reason})") from None
        if len(raw) > MAX_RESPONSE_BYTES:
            raise LLMError(
                "bad_response", f"the response is larger than {MAX_RESPONSE_BYTES} bytes"
            )
        return raw

    def _parse(self, raw: bytes) -> tuple[str, str | None, dict[str, Any] | None]:
        try:
            doc = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise LLMError("bad_response", "the response is not JSON") from None
        try:
            content = doc["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            raise LLMError(
                "bad_response", "the response has no choices[0].message.content"
            ) from None
        if not isinstance(content, str):
            raise LLMError("bad_response", "the reply's content is not text")
        model = doc.get("model") if isinstance(doc.get("model"), str) else None
        usage = doc.get("usage") if isinstance(doc.get("usage"), dict) else None
        return self.redact(content), model, usage
