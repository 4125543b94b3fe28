"""The feasibility pipeline: screens (which only prune) first, then the refiner (which plans motion)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping

from tampkit.core.errors import InputError, PluginError, TampkitError, blame
from tampkit.core.settings import build
from tampkit.core.feasibility import (CheckerContext, FeasibilityChecker, FeasibilityQuery,
                                          FeasibilityResult, check_all)


@dataclass
class CheckerStats:
    """Calls, rejections and seconds of one checker."""

    calls: int = 0
    rejected: int = 0
    abstained: int = 0          # queries a screen passed on unanswered (outside what it knows)
    time: float = 0.0


@dataclass
class FeasibilityPipeline:
    """Checkers in order: every screen must accept a step before the refiner is asked."""

    screens: list[FeasibilityChecker]
    refiner: FeasibilityChecker | None
    stats: dict[str, CheckerStats] = field(default_factory=dict)
    distributions: dict[str, str | None] = field(default_factory=dict)   # checker name -> who registered it

    @property
    def names(self) -> list[str]:
        """The checkers' names in order."""
        return [c.name for c in self.screens] + ([self.refiner.name] if self.refiner else [])

    def _run(self, checker: FeasibilityChecker, query: FeasibilityQuery) -> FeasibilityResult:
        st = self.stats.setdefault(checker.name, CheckerStats())
        t0 = time.perf_counter()
        try:
            res = checker.check(query)
        except (TampkitError, PluginError):
            raise
        except Exception as exc:
            raise self._blame(checker, exc, f"checking {query.action or query.kind}") from exc
        dt = time.perf_counter() - t0
        res.time = res.time or dt
        st.calls += 1
        st.time += dt
        st.rejected += not res.feasible
        st.abstained += bool(res.details.get("abstained"))
        return res

    def screen(self, query: FeasibilityQuery) -> FeasibilityResult | None:
        """The first screen's rejection of query, or None if every screen accepts it."""
        for c in self.screens:
            res = self._run(c, query)
            if not res.feasible:
                return res
        return None

    def answers(self, query: FeasibilityQuery) -> list[FeasibilityResult]:
        """Every checker's answer in order, up to the first "infeasible" (what `tampkit check` prints)."""
        out = []
        for c in self.screens:
            out.append(self._run(c, query))
            if not out[-1].feasible:
                return out
        if self.refiner is not None:
            out.append(self.refine(query))
        return out

    def screen_all(self, queries: list[FeasibilityQuery | None]) -> list[tuple[int, FeasibilityResult]]:
        """The screens' rejections of a plan's steps, [(step, rejection)] by step (None: a step without geometry).

        Each screen answers every step the screens before it accepted, in one batch (check_all).
        """
        asked = [(i, q) for i, q in enumerate(queries) if q is not None]
        rejected: dict[int, FeasibilityResult] = {}
        for c in self.screens:
            todo = [(i, q) for i, q in asked if i not in rejected]
            if not todo:
                break
            st = self.stats.setdefault(c.name, CheckerStats())
            t0 = time.perf_counter()
            try:
                results = check_all(c, [q for _, q in todo])
            except (TampkitError, PluginError):
                raise
            except Exception as exc:
                raise self._blame(c, exc, f"checking {len(todo)} steps at once") from exc
            st.time += time.perf_counter() - t0
            st.calls += len(todo)
            for (i, _), res in zip(todo, results):
                st.abstained += bool(res.details.get("abstained"))
                if not res.feasible:
                    rejected[i] = res
                    st.rejected += 1
        return sorted(rejected.items())

    def _blame(self, checker: FeasibilityChecker, exc: Exception, during: str) -> PluginError:
        """The error that names the checker whose code raised exc."""
        name = getattr(checker, "name", type(checker).__name__)
        return PluginError.raised("checker", name, self.distributions.get(name), exc, during)

    def refine(self, query: FeasibilityQuery) -> FeasibilityResult:
        """The refiner's answer (with a trajectory when feasible)."""
        assert self.refiner is not None
        return self._run(self.refiner, query)

    def close(self) -> None:
        """Close every checker."""
        for c in [*self.screens, *([self.refiner] if self.refiner else [])]:
            try:
                c.close()
            except Exception:
                pass


def build_pipeline(names: list[str], registry, scene, settings: Mapping[str, Any], seed: int
                   ) -> tuple[FeasibilityPipeline, list[str]]:
    """Instantiate the named checkers, each with its settings object (settings[name]: an instance of
    its settings dataclass, or a mapping over its defaults); a pipeline without a refiner gets the
    motion checker appended."""
    notes = []
    names = list(names)
    specs = [registry.get("checkers", n, key="feasibility.pipeline") for n in names]
    if not specs or not specs[-1].refines:
        specs.append(registry.get("checkers", "motion", key="feasibility.pipeline"))
        notes.append(f"feasibility pipeline {names} ends without a refiner: the motion checker refines")
    for s in specs[:-1]:
        if s.refines:
            raise InputError(f"checker {s.name!r} returns trajectories and must come last in the pipeline "
                             f"{[x.name for x in specs]}", source="feasibility.pipeline")
    dists = {s.name: getattr(getattr(registry, "checkers", {}).get(s.name), "distribution", None) for s in specs}
    checkers = []
    try:
        for s in specs:
            ctx = CheckerContext(scene, build(s.settings, settings.get(s.name), f"checkers.{s.name}"), seed)
            with blame("checker", s.name, dists[s.name], "being built"):
                checkers.append(s.factory(ctx))
    except BaseException:
        # the checkers built so far hold physics clients, models, processes: closed, not leaked
        FeasibilityPipeline(checkers, None).close()
        raise
    return FeasibilityPipeline(checkers[:-1], checkers[-1], distributions=dists), notes
