"""The strategy contract: a TAMP algorithm selectable by name (strategy=NAME)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol


class _Stop:
    """The type of STOP."""

    def __repr__(self) -> str:
        return "STOP"


STOP = _Stop()
"""What a progress callback returns to end a solve at its next candidate plan (IDTMP honours it)."""


class Strategy(Protocol):
    """Solves one TampProblem with a feasibility pipeline within a deadline."""

    name: str

    def solve(self, problem, pipeline, deadline: float, progress=None):
        """Return a tampkit.core.plan.SolveResult (the framework checks its plan: tampkit.tamp.verify)."""
        ...


@dataclass(frozen=True)
class StrategySpec:
    """A registered strategy: name, factory(settings, seed: int) -> Strategy, its settings dataclass.

    The factory receives an instance of `settings` (tampkit.core.settings), read by attribute.
    """

    name: str
    factory: Callable[[Any, int], Strategy] | str   # or "module:attr", imported on first use
    description: str = ""
    defaults: Mapping[str, Any] = field(default_factory=dict)   # deprecated: a mapping made into settings=
    needs_scene: bool = False     # False: also solves purely symbolic problems
    settings: type | None = None  # its settings dataclass; None: no settings

    def __post_init__(self) -> None:
        from tampkit.core.settings import defaults_of, settings_class

        cls = settings_class(self.name, self.settings, self.defaults, "strategy")
        object.__setattr__(self, "settings", cls)
        object.__setattr__(self, "defaults", defaults_of(cls))   # read-only view: the dataclass's defaults
