"""The prompted-LLM baseline (SPEC §9): an OpenAI-compatible chat endpoint, in-context
examples from ``train``, the JSON action schema, the state as text.

* :mod:`.client` — :class:`~agents.llm.client.ChatClient` (standard library; the API key
  only from the environment, never logged or written);
* :mod:`.prompt` — the messages and the reply parser;
* :mod:`.agent` — :class:`~agents.llm.agent.LLMAgent`, the harness method ``llm``.
"""
