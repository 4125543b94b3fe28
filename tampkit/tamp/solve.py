"""One solve: a strategy and a feasibility pipeline on a problem, and the framework's final check of the plan.

The plain-Python core under tampkit.api.solve, `tampkit solve` and the experiments (which reach it
from a composed config through tampkit.from_config). Every plan a strategy returns as solved is
checked here (tampkit.tamp.verify), whatever the strategy did itself: a plan the validator refuses
is the strategy's bug (a PluginError naming it); one the dense replay refuses is no plan.

The plugin registry (strategies, checkers, domains) is an argument, not an import: experiments are
plugins and call this module, so it must not import the module that loads plugins.
"""

from __future__ import annotations

import random
import time
from typing import Any, Callable, Mapping, Sequence

from tampkit.core.errors import InputError, PluginError, blame
from tampkit.core.limits import Deadline, LimitReached, SizeLimits, TimeLimitOverrun, current, solving
from tampkit.core.plan import SolveResult, SolveStats
from tampkit.core.settings import build
from tampkit.domain_pack import pddl_domain_name
from tampkit.tamp import verify
from tampkit.tamp.pipeline import FeasibilityPipeline, build_pipeline
from tampkit.tamp.problem import ProblemSource, TampProblem
from tampkit.tamp.strategy import StrategySpec


def distribution(registry, kind: str, spec: Any) -> str | None:
    """The distribution that registered spec (None for a spec it does not hold, or where it does not say)."""
    entry = getattr(registry, kind, {}).get(spec.name)
    return getattr(entry, "distribution", None) if getattr(entry, "spec", None) is spec else None


def load_source(source: ProblemSource, time_limit: float, size_limits: SizeLimits | None = None) -> TampProblem:
    """source loaded within time_limit (counted from now, or the deadline of the solve this runs in) and the size limits."""
    with solving(current() or Deadline(float(time_limit)), size_limits or SizeLimits()):
        return source.load()


def solve_problem(problem: TampProblem | ProblemSource, registry, *, strategy: str | StrategySpec = "idtmp",
                  settings: Any = None, checkers: Sequence[str] = ("motion",),
                  checker_settings: Mapping[str, Any] | None = None, feasibility: str | None = None,
                  time_limit: float = 300.0, seed: int = 0, size_limits: SizeLimits | None = None,
                  progress: Callable[[dict], Any] | None = None, started: float | None = None) -> SolveResult:
    """Solve problem (loaded, or a source loaded here within the time limit) with a strategy of registry.

    strategy is a registered strategy's name or a StrategySpec (not registered: a strategy tried
    from Python); settings its settings (an instance of its settings dataclass, or a mapping over its
    defaults), checkers the feasibility pipeline (a refiner is appended where it has none),
    checker_settings each checker's by name (instances or mappings); feasibility names the
    pipeline in the plan document. time_limit counts from started (a time.perf_counter() value;
    default: now) and bounds every phase: loading, checker set-up, search, motion and the final
    check. A phase it cuts short, or an input that grows past a size limit, gives an unsolved
    result that says so. The arguments are trusted: tampkit.api and the composed config check them.
    """
    t0 = time.perf_counter()
    c0 = time.process_time()
    deadline = Deadline(float(time_limit), t0 if started is None else started)
    seed = int(seed)
    random.seed(seed)
    strat_spec = strategy if isinstance(strategy, StrategySpec) else registry.get("strategies", strategy, key="strategy")
    strat_settings = build(strat_spec.settings, settings, "strategy")
    dist = distribution(registry, "strategies", strat_spec)
    source = problem if isinstance(problem, ProblemSource) else None
    loaded: TampProblem | None = None if source is not None else problem   # type: ignore[assignment]
    preloaded = loaded is not None
    pipeline: FeasibilityPipeline | None = None
    notes: list[str] = []
    closing = 0.0
    try:
        with solving(deadline, size_limits or SizeLimits()):
            try:
                deadline.check("starting up")
                if loaded is None:
                    assert source is not None
                    loaded = source.load()
                t_setup = time.perf_counter()
                with blame("strategy", strat_spec.name, dist, "being built"):
                    strat = strat_spec.factory(strat_settings, seed)
                notes = list(loaded.notes)
                if loaded.scene is not None:
                    pipeline, pnotes = build_pipeline(list(checkers), registry, loaded.scene,
                                                      dict(checker_settings or {}), seed)
                    notes.extend(pnotes)
                elif strat_spec.needs_scene:
                    raise InputError(f"strategy {strat_spec.name!r} needs a scene; domain {loaded.name!r} "
                                     "has none", source="strategy")
                setup_time = time.perf_counter() - t_setup
                deadline.check("setting up the checkers")
                with verify.session(loaded):
                    with blame("strategy", strat_spec.name, dist, "solving"):
                        result = strat.solve(loaded, pipeline, deadline, progress)
                    result = _final_check(loaded, result, strat_spec.name, dist)
                result.stats.setup_time = setup_time
            except (LimitReached, TimeLimitOverrun) as exc:
                result, notes = _cut_short(exc, loaded)
    except TimeLimitOverrun as exc:       # the alarm as the block ended: the same answer
        result, notes = _cut_short(exc, loaded)
    finally:
        if pipeline is not None:      # after the alarm is off: closing is never cut short
            t_close = time.perf_counter()
            pipeline.close()
            closing = time.perf_counter() - t_close
    if pipeline is not None:
        result.stats.setup_time += closing     # set-up and closing of the checkers
        result.checkers = {n: {"calls": c.calls, "rejected": c.rejected, "abstained": c.abstained,
                               "time": round(c.time, 6)} for n, c in pipeline.stats.items()}
    result.problem = _problem_section(loaded, source, seed, strat_spec.name, strat_settings, pipeline,
                                      checkers, feasibility)
    # total: from the call to the answer, set-up of checkers included; a problem loaded earlier
    # (and shared by the runs of a sweep) is charged its parse and ground time
    # (importing unified-planning on first use is process start-up, left out)
    result.stats.total_time = time.perf_counter() - t0 + (
        loaded.parse_time + loaded.ground_time if preloaded and loaded is not None else 0.0) - (
        loaded.startup_time if loaded is not None and not preloaded else 0.0)
    # the same span in this process's CPU seconds: what a loaded machine does not inflate
    result.stats.cpu_time = time.process_time() - c0 - (
        loaded.startup_cpu_time if loaded is not None and not preloaded else 0.0)
    result.notes = notes + result.notes
    if loaded is not None and loaded.scene is not None:
        from tampkit.world.replay import scene_document

        result.scene = scene_document(loaded.scene)
    account_time(result.stats)
    return result


def _final_check(problem: TampProblem, result: Any, name: str, dist: str | None) -> SolveResult:
    """The strategy's result with its plan checked: the checked steps, or no plan (the dense replay
    refused it); a result that is none, or a plan the validator refuses, is the strategy's bug."""
    if not isinstance(result, SolveResult):
        raise PluginError("strategy", name, dist, f"returned {type(result).__name__}, not a SolveResult")
    if not result.solved:
        return result
    verdict = verify.final_check(problem, result.steps)
    result.stats.validation_time += verdict.validation_time
    result.stats.verify_time += verdict.replay_time
    if verdict.symbolic:
        raise PluginError("strategy", name, dist, f"returned a plan that is not one: {verdict.reason()}")
    if not verdict.ok:
        result.notes.append(f"the final check refused the plan strategy {name!r} returned: {verdict.reason()}")
        return SolveResult(False, [], result.stats, {}, reason=f"the plan strategy {name!r} returned failed the "
                           f"final check ({verdict.reason(1)})", notes=result.notes)
    result.steps = list(verdict.steps)
    return result


def account_time(stats: SolveStats) -> None:
    """Set other_time: what total_time holds beyond the phases measured one by one."""
    s = stats
    phases = (s.parse_time + s.ground_time + s.setup_time + s.encode_time + s.solve_time + s.upper_bound_time
              + s.feasibility_time + s.interface_time + s.learn_time + s.validation_time + s.verify_time)
    s.other_time = max(0.0, s.total_time - phases)


def _cut_short(exc: BaseException, problem: TampProblem | None) -> tuple[SolveResult, list[str]]:
    """The result of a solve that a limit cut short before the strategy had an answer: why, and what was measured."""
    result = SolveResult(False, [], SolveStats(), {}, reason=str(exc))
    if problem is None:
        return result, []
    result.stats.parse_time, result.stats.ground_time = problem.parse_time, problem.ground_time
    return result, list(problem.notes)


def _problem_section(problem: TampProblem | None, source: ProblemSource | None, seed: int, strategy: str,
                     strat_settings: Any, pipeline: FeasibilityPipeline | None, checkers: Sequence[str],
                     feasibility: str | None) -> dict:
    """The plan document's `problem` section (from the source where loading was cut short)."""
    label = feasibility if feasibility is not None else "+".join(checkers)
    if problem is None:
        assert source is not None
        scene = source.scene_file is not None
        return {"domain": source.name, "pddl_domain": pddl_domain_name(source.domain_file),
                "domain_file": source.domain_file, "problem_file": source.problem_file,
                "resolution": float(source.resolution) if scene else None, "locations": None, "seed": seed,
                "strategy": strategy, "feasibility": label if scene else None,
                "pipeline": list(checkers) if scene else [], "generalisation": _generalisation(strat_settings)}
    return {
        "domain": problem.name,
        "pddl_domain": pddl_domain_name(problem.pddl.domain_file),
        "domain_file": problem.pddl.domain_file,
        "problem_file": problem.pddl.problem_file,
        "resolution": problem.resolution,
        "locations": problem.discretisation.generator if problem.discretisation is not None else None,
        "seed": seed,
        "strategy": strategy,
        "feasibility": label if problem.scene is not None else None,
        "pipeline": pipeline.names if pipeline is not None else [],
        "generalisation": _generalisation(strat_settings),
    }


def _generalisation(settings: Any) -> str | None:
    """The strategy's generalisation setting as the plan document records it (None where it has none)."""
    value = getattr(settings, "generalisation", None)
    return None if value is None else str(getattr(value, "value", value))
