"""One solve, from composed settings to a verified result (what `tampkit solve` and experiments call).

The plugin registry (strategies, checkers, domains) is an argument, not an import: experiments are
plugins and call these functions, so this module must not import the module that loads plugins.
"""

from __future__ import annotations

import random
import time
from pathlib import Path
from typing import Callable

from omegaconf import DictConfig

from tampkit.tamp.settings import plain
from tampkit.core.limits import Deadline, LimitReached, SizeLimits, TimeLimitOverrun, current, solving
from tampkit.domain_pack import DomainSpec, pddl_domain_name, resolve_problem_file
from tampkit.core.errors import InputError
from tampkit.tamp.pipeline import build_pipeline
from tampkit.tamp.problem import TampProblem, build_problem
from tampkit.core.plan import SolveResult, SolveStats


def resolve_domain(cfg: DictConfig, reg) -> tuple[DomainSpec, str, str | None]:
    """(domain spec, problem file, scene file) named by the domain settings (registry reg)."""
    d = cfg.domain
    if d.file is not None:
        path = Path(d.file)
        if not path.is_file():
            raise InputError("domain file not found", source=str(path))
        spec = DomainSpec(d.name or path.parent.name, str(path.resolve()), "", None)
        if d.problem is None:
            raise InputError("a domain file needs a problem file", source="domain.problem")
    else:
        spec = reg.get("domains", d.name, key="domain")
    problem = resolve_problem_file(spec, d.problem)
    scene = d.scene if d.scene is not None else spec.scene
    if d.scene is not None and not Path(d.scene).is_file():
        raise InputError("scene file not found", source=str(d.scene))
    return spec, problem, scene


def size_limits(cfg: DictConfig) -> SizeLimits:
    """The size limits the settings name (max_locations, max_ground_actions)."""
    return SizeLimits(int(cfg.max_locations), int(cfg.max_ground_actions))


def load(cfg: DictConfig, reg) -> TampProblem:
    """The problem the settings name, parsed, discretised and grounded, within time_limit and the size limits.

    Inside a solve the solve's deadline applies; called alone (a sweep loading once for its runs,
    `tampkit check`), time_limit counts from this call.
    """
    from tampkit.tamp.settings import location_choice

    spec, problem_file, scene_file = resolve_domain(cfg, reg)
    with solving(current() or Deadline(float(cfg.time_limit)), size_limits(cfg)):
        return build_problem(spec.name, spec.domain, problem_file, scene_file, float(cfg.resolution),
                             lambda scene: location_choice(cfg, scene.locations, reg), int(cfg.seed))


def solve(cfg: DictConfig, reg, progress: Callable[[dict], None] | None = None,
          problem: TampProblem | None = None, started: float | None = None) -> SolveResult:
    """Solve the problem the settings name with the strategy and feasibility pipeline of registry reg.

    time_limit counts from started (a time.perf_counter() value; default: now) and bounds every
    phase: loading, checker set-up, search and motion. A phase it cuts short, or an input that
    grows past a size limit, gives an unsolved result that says so.
    """
    t0 = time.perf_counter()
    c0 = time.process_time()
    deadline = Deadline(float(cfg.time_limit), t0 if started is None else started)
    seed = int(cfg.seed)
    random.seed(seed)
    strat_settings = plain(cfg.strategy)
    strat_spec = reg.get("strategies", strat_settings.pop("name"), key="strategy")
    preloaded = problem is not None
    pipeline = None
    try:
        with solving(deadline, size_limits(cfg)):
            try:
                deadline.check("starting up")
                if problem is None:
                    problem = load(cfg, reg)
                t_setup = time.perf_counter()
                strategy = strat_spec.factory(strat_settings, seed)
                notes = list(problem.notes)
                if problem.scene is not None:
                    pipeline, pnotes = build_pipeline(list(plain(cfg.feasibility.pipeline)), reg, problem.scene,
                                                      plain(cfg.checkers) or {}, seed)
                    notes.extend(pnotes)
                elif strat_spec.needs_scene:
                    raise InputError(f"strategy {strat_spec.name!r} needs a scene; domain {problem.name!r} "
                                     "has none", source="strategy")
                setup_time = time.perf_counter() - t_setup
                deadline.check("setting up the checkers")
                result = strategy.solve(problem, pipeline, deadline, progress)
                result.stats.setup_time = setup_time
            except (LimitReached, TimeLimitOverrun) as exc:
                result, notes = _cut_short(exc, problem)
    except TimeLimitOverrun as exc:       # the alarm as the block ended: the same answer
        result, notes = _cut_short(exc, problem)
    finally:
        if pipeline is not None:      # after the alarm is off: closing is never cut short
            t_close = time.perf_counter()
            pipeline.close()
            closing = time.perf_counter() - t_close
    if pipeline is not None:
        result.stats.setup_time += closing     # set-up and closing of the checkers
    if pipeline is not None:
        result.checkers = {n: {"calls": c.calls, "rejected": c.rejected, "abstained": c.abstained,
                               "time": round(c.time, 6)} for n, c in pipeline.stats.items()}
    result.problem = _problem_section(cfg, reg, problem, seed, strat_spec.name, strat_settings, pipeline)
    # total: from the call to the answer, set-up of checkers included; a problem loaded earlier
    # (and shared by the runs of a sweep) is charged its parse and ground time
    # (importing unified-planning on first use is process start-up, left out)
    result.stats.total_time = time.perf_counter() - t0 + (
        problem.parse_time + problem.ground_time if preloaded and problem is not None else 0.0) - (
        problem.startup_time if problem is not None and not preloaded else 0.0)
    # the same span in this process's CPU seconds: what a loaded machine does not inflate
    result.stats.cpu_time = time.process_time() - c0 - (
        problem.startup_cpu_time if problem is not None and not preloaded else 0.0)
    result.notes = notes + result.notes
    if problem is not None and problem.scene is not None:
        from tampkit.world.replay import scene_document

        result.scene = scene_document(problem.scene)
    account_time(result.stats)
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


def _problem_section(cfg: DictConfig, reg, problem: TampProblem | None, seed: int, strategy: str,
                     strat_settings: dict, pipeline) -> dict:
    """The plan document's `problem` section (from the settings where loading was cut short)."""
    if problem is None:
        spec, problem_file, scene_file = resolve_domain(cfg, reg)
        return {"domain": spec.name, "pddl_domain": pddl_domain_name(spec.domain), "domain_file": spec.domain,
                "problem_file": problem_file, "resolution": float(cfg.resolution) if scene_file else None,
                "locations": None, "seed": seed, "strategy": strategy,
                "feasibility": str(cfg.feasibility.name) if scene_file else None,
                "pipeline": list(plain(cfg.feasibility.pipeline)) if scene_file else [],
                "generalisation": strat_settings.get("generalisation")}
    return {
        "domain": problem.name,
        "pddl_domain": pddl_domain_name(problem.pddl.domain_file),
        "domain_file": problem.pddl.domain_file,
        "problem_file": problem.pddl.problem_file,
        "resolution": problem.resolution,
        "locations": problem.discretisation.generator if problem.discretisation is not None else None,
        "seed": seed,
        "strategy": strategy,
        "feasibility": str(cfg.feasibility.name) if problem.scene is not None else None,
        "pipeline": pipeline.names if pipeline is not None else [],
        "generalisation": strat_settings.get("generalisation"),
    }
