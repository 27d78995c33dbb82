"""OrigamiCode's plain values: a category's parameters, a category, and a task instance.

A *category* (one traditional model, e.g. the crane) is a parameterized generator: for a
setting of its parameters it writes a line-mode program from the blank square
(:class:`~fold_env.sim.program.LineStep` s in paper points). An *instance* is one
(category, setting, symmetry): the program mapped by one of the 8 symmetries of the square,
replayed through Level-0, and grounded as token actions on its final canonical crease
pattern G* (:mod:`fold_env.sim.ground`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product
from typing import Any

from ..cp.pattern import CreasePattern
from ..sim.actions import FoldAction
from ..sim.program import LineStep
from ..sim.state import FoldState

__all__ = ["TIERS", "Category", "Param", "TaskInstance"]

#: The three tiers in order, with their sizes in the paper (10 / 10 / 5 categories).
TIERS = ("simple", "intermediate", "complex")

Value = Any
Setting = Mapping[str, Value]


@dataclass(frozen=True)
class Param:
    """One geometric or structural parameter of a category.

    ``values`` appear in training (and in the IID splits); ``ood`` values are held out:
    every instance using one belongs to the OOD split only. A held-out value is a
    structural option (a fold left out, another number of pleats or twists), never a
    step of a continuous parameter: the OOD split tests crease structures that training
    never shows (:attr:`Category.ood_combos` holds out combinations of options instead). ``words`` gives each value's
    phrase for prompts ("with a long neck"); a value without a phrase adds no words.
    """

    name: str
    values: tuple[Value, ...]
    ood: tuple[Value, ...] = ()
    words: Mapping[Value, str] = field(default_factory=dict)
    doc: str = ""

    def __post_init__(self) -> None:
        if not self.values:
            raise ValueError(f"parameter {self.name!r} has no training values")
        if set(self.values) & set(self.ood):
            raise ValueError(f"parameter {self.name!r}: a value is both IID and OOD")

    @property
    def all_values(self) -> tuple[Value, ...]:
        return (*self.values, *self.ood)


@dataclass(frozen=True)
class Category:
    """A model family: metadata, parameters, and the program generator.

    ``program(setting)`` returns the line-mode program for one setting (a mapping from
    every parameter name to one of its values). ``source`` says which diagram convention the
    program follows (where it comes from, steps, ops used, final form).
    """

    name: str
    tier: str
    title: str
    nouns: tuple[str, ...]
    source: str
    final: str  # "flat" or "3d"
    params: tuple[Param, ...]
    program: Callable[[Setting], Sequence[LineStep]]
    ood_doc: str = ""
    #: Held-out combinations of options, each seen apart in training: a setting matching
    #: every ``name: value`` of one of them is OOD.
    ood_combos: tuple[Mapping[str, Value], ...] = ()
    #: Combinations left out of :meth:`settings` because they fold the same model as
    #: another setting (an option that only matters where another one is present).
    redundant: tuple[Mapping[str, Value], ...] = ()

    def __post_init__(self) -> None:
        if self.tier not in TIERS:
            raise ValueError(f"category {self.name!r}: tier must be one of {TIERS}")
        if not self.nouns:
            raise ValueError(f"category {self.name!r} needs at least one noun for prompts")
        params = {p.name: p for p in self.params}
        # A redundant combination may name any value, an OOD one only training values
        # (each option of a held-out combination is seen in training).
        for kind, combos in (("redundant", self.redundant), ("OOD", self.ood_combos)):
            for combo in combos:
                for k, v in combo.items():
                    p = params.get(k)
                    values = () if p is None else p.all_values if kind == "redundant" else p.values
                    if v not in values:
                        what = "a value" if kind == "redundant" else "a training value"
                        raise ValueError(
                            f"category {self.name!r}: {kind} combination {dict(combo)} "
                            f"names {k}={v!r}, which is not {what} of a parameter"
                        )

    def settings(self) -> list[dict[str, Value]]:
        """Every parameter setting, in a fixed order (the product of the value lists, less
        the ``redundant`` combinations)."""
        names = [p.name for p in self.params]
        settings = (
            dict(zip(names, combo, strict=True))
            for combo in product(*(p.all_values for p in self.params))
        )
        return [
            s
            for s in settings
            if not any(all(s[k] == v for k, v in c.items()) for c in self.redundant)
        ]

    def is_ood(self, setting: Setting) -> bool:
        """Whether the setting is a structural holdout (a held-out value or combination)."""
        if any(setting[p.name] in p.ood for p in self.params):
            return True
        return any(all(setting[k] == v for k, v in c.items()) for c in self.ood_combos)

    def words(self, setting: Setting) -> list[str]:
        """The setting's phrases for prompts, in parameter order."""
        out = []
        for p in self.params:
            phrase = p.words.get(setting[p.name], "")
            if phrase:
                out.append(phrase)
        return out


@dataclass(frozen=True)
class TaskInstance:
    """One verified task: the target crease pattern, the expert token program, its states.

    ``cp`` is G*, the final canonical crease pattern with the final M/V/F labels (z₀);
    ``states[0]`` is the unfolded start on G*, ``states[-1]`` the target; ``actions[k]`` takes
    ``states[k]`` to ``states[k + 1]`` under :meth:`Level0Sim.step`. ``line_program`` is the
    authored program (after the symmetry) that produced them.
    """

    id: str
    category: str
    tier: str
    setting: Mapping[str, Value]
    symmetry: str
    ood: bool
    line_program: tuple[LineStep, ...]
    cp: CreasePattern
    actions: tuple[FoldAction, ...]
    states: tuple[FoldState, ...]
    #: how the token program was found: "direct" (grounding search on this instance's own
    #: line-mode run) or "transported" (the identity instance's program carried through
    #: the symmetry and replayed; see :mod:`fold_env.tasks.build`)
    grounding: str = "direct"

    @property
    def start(self) -> FoldState:
        return self.states[0]

    @property
    def target(self) -> FoldState:
        return self.states[-1]

    @property
    def expert_actions(self) -> tuple[FoldAction, ...]:
        """The token program followed by ``stop`` (what an expert agent emits)."""
        return (*self.actions, FoldAction.make("stop"))

    @property
    def n_steps(self) -> int:
        return len(self.actions)
