"""replan: the IDTMP loop on a classical planner instead of the incremental SMT one.

The loop, the feasibility pipeline and what a failure teaches are IDTMP's (strategies/idtmp.py);
only the task planner differs. Fast Downward (through unified-planning's up-fast-downward) plans
from scratch after each failure on the user's problem with every learned constraint compiled in
as an extra precondition of the failed action's schema (planning/classical.py). It is the
baseline the SMT strategy is measured against: no incremental solving, no horizons, and with
the default LAMA search no promise of shortest plans (`planner: fast-downward-opt` gives them).
"""

from __future__ import annotations

from tampkit.core.errors import InputError
from tampkit.core.settings import defaults_of
from tampkit.planning.classical import PLANNERS, ClassicalError, ClassicalTaskPlanner, unsupported_features
from tampkit.strategies.idtmp import Idtmp
from tampkit.strategies.settings import ReplanSettings

DEFAULTS = defaults_of(ReplanSettings)   # deprecated: ReplanSettings holds the defaults (kept for older plugins)


class Replan(Idtmp):
    """IDTMP's loop with a classical planner that re-plans per failure; its settings: ReplanSettings."""

    name = "replan"
    settings_class: type = ReplanSettings

    def make_planner(self, task):
        # asked before the search: a planner that cannot read the domain would otherwise fail at
        # its first call, deep in the loop
        try:
            missing = unsupported_features(task, self.settings.planner)
        except ClassicalError as exc:
            raise InputError(str(exc), source="strategy.planner") from None
        if missing:
            others = [p for p in PLANNERS if p != self.settings.planner]
            raise InputError(f"{self.settings.planner} cannot plan for this domain: it does not support "
                             f"{', '.join(f.lower() for f in missing)}; use strategy.planner="
                             f"{' or '.join(others)}", source="strategy.planner")
        return ClassicalTaskPlanner(task, planner=self.settings.planner,
                                    max_horizon=int(self.settings.max_horizon),
                                    clear_at_last_horizon=bool(self.settings.clear_at_last_horizon))

