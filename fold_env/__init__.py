"""fold_env: origami folding as a planning and reinforcement-learning problem.

Layers, each importing only those above it:

* :mod:`fold_env.cp` — crease patterns in the FOLD data model (files, planarization,
  canonical form, local checks);
* :mod:`fold_env.render` — pictures.

The Level-0 simulator, the OrigamiCode tasks and the Gymnasium environment build on
these (see the issues in the tracker for their status).

Importing ``fold_env`` registers ``Origami-v0`` and ``OrigamiGraph-v0`` with Gymnasium
(entry-point strings: the env module itself is imported only by ``gym.make``).
"""

from .cp import CreasePattern, CreasePatternError, load, save

__version__ = "0.1.0"


def _register_envs() -> None:
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:  # gymnasium is a dependency; tolerate a partial install
        return
    for env_id, obs_mode in (("Origami-v0", "dict"), ("OrigamiGraph-v0", "graph")):
        if env_id not in registry:
            register(
                id=env_id,
                entry_point="fold_env.envs.origami.env:OrigamiEnv",
                max_episode_steps=32,
                kwargs={"obs_mode": obs_mode},
            )


_register_envs()

__all__ = ["CreasePattern", "CreasePatternError", "__version__", "load", "save"]
