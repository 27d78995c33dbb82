"""The RL baselines (SPEC §9): PPO (stable-baselines3) and MaskablePPO (sb3-contrib) with
the graph features extractor, one goal-conditioned policy per tier.

* :mod:`.config` — :class:`RLConfig` and ``configs/rl.yaml`` (no torch);
* :mod:`.envs` — the env a tier policy trains and acts on (no torch);
* :mod:`.policy` — SB3 models, policies and their safetensors checkpoints;
* :mod:`.train` — ``learn2fold train rl --algo {ppo,maskable_ppo} --tier T``;
* :mod:`.agent` — :class:`~agents.rl.agent.RLAgent`, the harness methods ``ppo`` and
  ``maskable_ppo``.

Design and budgets: ``docs/design/baselines.md``. Importing this package imports neither
torch nor stable-baselines3.
"""
