"""The methods the harness can run, by name: an open registry.

A method is a factory ``make(options) -> Agent`` (options: the harness's ``--config``
values and flags, a plain dict) with a one-line description. The built-in methods register
themselves here lazily (their modules import torch and checkpoints only when run); a
new baseline calls :func:`register_method` from its own module and names that module in
:data:`BUILTIN_MODULES` or imports it before the harness runs — the harness itself never
changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from typing import Any

from ..base import Agent

__all__ = ["BUILTIN_MODULES", "MethodSpec", "get_method", "list_methods", "register_method"]


@dataclass(frozen=True)
class MethodSpec:
    name: str
    make: Callable[[dict[str, Any]], Agent]
    description: str


_METHODS: dict[str, MethodSpec] = {}

#: Modules whose import registers methods (looked up when a name is not known yet).
BUILTIN_MODULES: tuple[str, ...] = ("agents.evaluation.builtin",)


def register_method(name: str, make: Callable[[dict[str, Any]], Agent], description: str) -> None:
    """Make ``name`` runnable by the harness (a second registration of a name is an error)."""
    if name in _METHODS and _METHODS[name].make is not make:
        raise ValueError(f"method {name!r} is registered already")
    _METHODS[name] = MethodSpec(name, make, description)


def _load_builtins() -> None:
    for module in BUILTIN_MODULES:
        import_module(module)


def get_method(name: str) -> MethodSpec:
    """The method called ``name`` (``KeyError`` listing the known ones)."""
    if name not in _METHODS:
        _load_builtins()
    try:
        return _METHODS[name]
    except KeyError:
        raise KeyError(f"unknown method {name!r}; known: {', '.join(sorted(_METHODS))}") from None


def list_methods() -> list[MethodSpec]:
    _load_builtins()
    return [_METHODS[k] for k in sorted(_METHODS)]
