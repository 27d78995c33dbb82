"""fold_env: origami folding as a planning and reinforcement-learning problem.

Layers, each importing only those above it:

* :mod:`fold_env.cp` — crease patterns in the FOLD data model (files, planarization,
  canonical form, local checks);
* :mod:`fold_env.sim` — the Level-0 simulator: flat folded geometry, layer orders, steps,
  and the flat-foldability check (:func:`fold_env.check`);
* :mod:`fold_env.tasks` — the OrigamiCode benchmark; :mod:`fold_env.envs` — the Gymnasium
  environment; :mod:`fold_env.render` — pictures.

>>> import fold_env
>>> report = fold_env.check(fold_env.load("fold_env/data/crane.fold"))  # doctest: +SKIP
>>> report.flat_foldable, report.reason                                  # doctest: +SKIP
(True, 'ok')

Importing ``fold_env`` registers ``Origami-v0`` and ``OrigamiGraph-v0`` with Gymnasium
(entry-point strings: the env module itself is imported only by ``gym.make``). When
Gymnasium is not imported yet, the registration waits for it: it runs the moment
``gymnasium`` is imported (so ``import fold_env`` does not pay for importing Gymnasium
where no env is made, e.g. ``learn2fold check``).
"""

from __future__ import annotations

import sys
from importlib.abc import Loader, MetaPathFinder
from importlib.machinery import ModuleSpec
from types import ModuleType
from typing import Any

from .cp import CreasePattern, CreasePatternError, load, save

__version__ = "0.1.0"

_REGISTRATION = "gymnasium.envs.registration"


def _register_envs(registration: ModuleType | None = None) -> None:
    if registration is None:
        try:
            import gymnasium.envs.registration as registration
        except ImportError:  # gymnasium is a dependency; tolerate a partial install
            return
    for env_id, obs_mode in (("Origami-v0", "dict"), ("OrigamiGraph-v0", "graph")):
        if env_id not in registration.registry:
            registration.register(
                id=env_id,
                entry_point="fold_env.envs.origami.env:OrigamiEnv",
                max_episode_steps=32,
                kwargs={"obs_mode": obs_mode},
            )


class _RegisterOnLoad(Loader):
    """Runs Gymnasium's registration module, then registers our envs in it."""

    def __init__(self, loader: Loader) -> None:
        self._loader = loader

    def create_module(self, spec: ModuleSpec) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self._loader.exec_module(module)
        _register_envs(module)


class _RegisterWhenGymnasiumLoads(MetaPathFinder):
    """Finds ``gymnasium.envs.registration`` like the other finders do, and wraps its
    loader so that our envs are registered as soon as the module exists."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> ModuleSpec | None:
        if name != _REGISTRATION:
            return None
        sys.meta_path[:] = [f for f in sys.meta_path if f is not self]  # once only
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            spec = find(name, path, target) if find is not None else None
            if spec is not None:
                if spec.loader is not None:
                    spec.loader = _RegisterOnLoad(spec.loader)
                return spec
        return None


if _REGISTRATION in sys.modules:
    _register_envs(sys.modules[_REGISTRATION])
elif not any(isinstance(f, _RegisterWhenGymnasiumLoads) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())


def __getattr__(name: str) -> Any:
    # ``fold_env.check``: the flat-foldability check (fold_env.sim.check), imported on use.
    if name in ("check", "CheckReport"):
        from .sim import check as _check_module

        value = getattr(_check_module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CheckReport",
    "CreasePattern",
    "CreasePatternError",
    "__version__",
    "check",
    "load",
    "save",
]
