"""The evaluation harness (SPEC §10): methods by name, episodes, the paper's metrics.

* :mod:`.registry` — the open method registry (``register_method``);
* :mod:`.episode` — one episode of an agent on a task, checked by Level-0;
* :mod:`.metrics` — per-episode counts and the summary metrics with bootstrap intervals;
* :mod:`.harness` — every prompt of a split × runs, resumable, parallel;
* :mod:`.report` — the summary files, plots and state-card strips.
"""
