# Prompted-LLM baseline (agents/llm): an OpenAI-compatible chat endpoint.
#   learn2fold eval --method llm --split val --llm-url http://HOST:PORT/v1 --llm-model NAME
# The API key is read from the environment variable named here, never from this file, and is
# never logged or written to any output.
url: ""                      # or --llm-url (POSTs to <url>/chat/completions)
model: ""                    # or --llm-model
api_key_env: L2F_LLM_API_KEY
timeout_s: 60
retries: 1                   # for timeouts, connection errors, 429 and 5xx
backoff_s: 2.0
temperature: 0.2
max_tokens: 256
n_examples: 2                # expert programs from train in the prompt
examples_from: same_category # same_category | any (a user's CP: dog_face)
max_prompt_chars: 24000      # the user message's cap: examples are dropped first, then edges
max_history: 16              # earlier proposals (and their outcome) shown
reply_chars: 300             # of each reply kept in the trace
