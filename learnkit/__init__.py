"""Training utilities shared by the world model and the LM proposer.

* :mod:`.config` — YAML configs into dataclasses, with ``key=value`` overrides;
* :mod:`.checkpoint` — weights as safetensors with a JSON sidecar (never pickle), atomic
  writes, and the training state that a killed run resumes from;
* :mod:`.runtime` — seeding, device choice (CPU by default, CUDA when present), DDP when
  launched with ``torchrun``;
* :mod:`.runlog` — CSV and TensorBoard logs of a run.

It depends on torch (and PyYAML, safetensors), never on the env: the learned packages
(``world_model``, ``agents``) use it, ``fold_env`` does not.
"""
