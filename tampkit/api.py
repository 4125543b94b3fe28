"""tampkit from Python: load a problem, solve it, read the typed result (docs/python-api.md).

    from tampkit import api
    problem = api.load_problem("unpack", resolution=0.1)
    result = api.solve(problem, strategy="idtmp", checkers=["motion"], time_limit=60)
    result.solved, [s.text for s in result.steps], result.document()

Plain values in, no Hydra config needed; every argument is checked as the command line checks
its settings (an InputError names the argument). `tampkit solve` and the experiments reach the
same code (tampkit.tamp.solve) from their composed settings, and the framework checks every
returned plan (tampkit.tamp.verify) whichever strategy made it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from tampkit.core.errors import InputError
from tampkit.core.limits import SizeLimits
from tampkit.tamp.problem import ProblemSource, TampProblem
from tampkit.core.plan import PlanStep, SolveResult, SolveStats
from tampkit.tamp.strategy import STOP, StrategySpec
from tampkit.tamp.verify import Verdict, verify_plan

__all__ = ["load_problem", "solve", "verify_plan", "TampProblem", "SolveResult", "SolveStats", "PlanStep",
           "Verdict", "STOP", "StrategySpec"]

DEFAULT_TIME_LIMIT = 300.0      # conf/config.yaml's time_limit
DEFAULT_RESOLUTION = 0.04       # ... and resolution


def _registry(registry):
    if registry is not None:
        return registry
    from tampkit.plugins.manager import registry as loaded

    return loaded()


def _positive(value: Any, key: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InputError(f"must be a positive finite number of {unit}, got {value!r}", source=key)
    return float(value)


def _whole(value: Any, key: str, least: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or (least is not None and value < least):
        raise InputError(f"must be a whole number{f' >= {least}' if least is not None else ''}, got {value!r}",
                         source=key)
    return value


def _mapping(value: Any, key: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise InputError(f"expected a mapping of settings, got {type(value).__name__}", source=key)
    return dict(value)


def _source(domain: str | Path, problem: str | Path | None, scene: str | Path | None, resolution: float, seed: int,
            locations: str | None, location_settings: Mapping[str, Any] | None, reg) -> ProblemSource:
    """What load_problem loads: a registered domain (by name) or a pack folder or domain file."""
    from tampkit.tamp.settings import choose_locations, settings_object
    from tampkit.domain_pack import is_registered_name, looks_like_path, pack_files, resolve_problem_file

    if not isinstance(domain, (str, Path)) or not str(domain):
        raise InputError(f"expected a registered domain's name or a path, got {domain!r}", source="domain")
    resolution = _positive(resolution, "resolution", "metres")
    seed = _whole(seed, "seed")
    given = _mapping(location_settings, "location_settings")
    if locations is not None:
        spec = reg.get("locations", locations, key="locations")
        settings_object(spec.settings, given, f"locations.{locations}")
    elif given:
        raise InputError("settings for which generator? give locations=NAME too", source="location_settings")
    text = str(domain)
    if isinstance(domain, str) and is_registered_name(text, reg.domains):
        spec = reg.get("domains", text, key="domain")
        problem_file = resolve_problem_file(spec, None if problem is None else str(problem))
        if scene is not None and not Path(scene).is_file():
            raise InputError("scene file not found", source=f"scene {scene}")
        scene_file = str(Path(scene).resolve()) if scene is not None else spec.scene
        name, domain_file = spec.name, spec.domain
    elif looks_like_path(text) or Path(text).exists():
        files = pack_files(text, None if problem is None else str(problem), None if scene is None else str(scene),
                           source="domain")
        name, domain_file, problem_file, scene_file = files.name, files.domain, files.problem, files.scene
    else:
        reg.get("domains", text, key="domain")        # unknown: the error lists the registered ones
        raise AssertionError("unreachable")
    return ProblemSource(name, domain_file, problem_file, scene_file, resolution, seed,
                         lambda s: choose_locations(locations, lambda n: given if n == locations else {},
                                                    s.locations, reg))


def load_problem(domain: str | Path, problem: str | Path | None = None, scene: str | Path | None = None, *,
                 resolution: float = DEFAULT_RESOLUTION, seed: int = 0, locations: str | None = None,
                 location_settings: Mapping[str, Any] | None = None, time_limit: float = DEFAULT_TIME_LIMIT,
                 max_locations: int = SizeLimits.locations, max_ground_actions: int = SizeLimits.ground_actions,
                 registry=None) -> TampProblem:
    """Parse, discretise and ground a problem, as `tampkit solve DOMAIN [PROBLEM] [--scene SCENE]` names it.

    domain: a registered domain's name (`tampkit plugins`), a pack folder or a domain file;
    problem: a problem file or a problem's name in the pack (default: the pack's); scene: a scene
    file (default: the pack's). resolution: metres between grid locations; locations: a placement
    generator by name (default: the scene's choice, else the grid) and location_settings its
    settings. Raises InputError for bad input and LimitReached past time_limit or a size limit.
    """
    from tampkit.tamp.solve import load_source

    reg = _registry(registry)
    src = _source(domain, problem, scene, resolution, seed, locations, location_settings, reg)
    limit = _positive(time_limit, "time_limit", "seconds")
    sizes = SizeLimits(_whole(max_locations, "max_locations", 1), _whole(max_ground_actions, "max_ground_actions", 1))
    return load_source(src, limit, sizes)


def solve(problem: TampProblem | str | Path, *, strategy: str | StrategySpec = "idtmp", checkers: Sequence[str] = ("motion",),
          settings: Any = None, checker_settings: Mapping[str, Any] | None = None,
          time_limit: float = DEFAULT_TIME_LIMIT, seed: int = 0, progress: Callable[[dict], Any] | None = None,
          feasibility: str | None = None, registry=None) -> SolveResult:
    """Solve a problem with a strategy and a feasibility pipeline; the result's plan passed the final check.

    problem: what load_problem returned, or a domain as load_problem takes it (then loaded here,
    with its defaults, within time_limit). strategy: a registered strategy's name, or a
    StrategySpec (a strategy tried without registering it); settings its
    settings: a mapping over its defaults (as `strategy.KEY=VALUE`) or an instance of its settings
    dataclass (`IdtmpSettings(max_horizon=8)`). checkers: the feasibility pipeline, screens
    first, a refiner last (the motion checker is appended where none is); checker_settings:
    {checker: {key: value} or a settings instance}. progress: called with an event per candidate plan (docs/python-api.md);
    returning STOP ends the solve with no plan. feasibility: the pipeline's name in the plan
    document (default: the checkers joined by "+"). No plan within the limits is a result with
    solved False and a reason, not an exception.
    """
    from tampkit.tamp.settings import settings_object
    from tampkit.tamp.solve import solve_problem

    reg = _registry(registry)
    limit = _positive(time_limit, "time_limit", "seconds")
    seed = _whole(seed, "seed")
    if isinstance(strategy, StrategySpec):
        spec = strategy
    elif isinstance(strategy, str):
        spec = reg.get("strategies", strategy, key="strategy")
    else:
        raise InputError(f"expected a strategy's name or a StrategySpec, got {strategy!r}", source="strategy")
    given = settings_object(spec.settings, settings if isinstance(settings, spec.settings)
                            else _mapping(settings, "settings"), "strategy")
    if isinstance(checkers, str) or not isinstance(checkers, Sequence) or not checkers:
        raise InputError(f"expected a non-empty list of checker names, got {checkers!r}", source="checkers")
    for n in checkers:
        reg.get("checkers", n, key="checkers")
    per_checker = _mapping(checker_settings, "checker_settings")
    filled = {}
    for n, values in per_checker.items():
        cspec = reg.get("checkers", n, key=f"checker_settings.{n}")
        filled[n] = settings_object(cspec.settings, values if isinstance(values, cspec.settings)
                                    else _mapping(values, f"checker_settings.{n}"), f"checkers.{n}")
    if progress is not None and not callable(progress):
        raise InputError(f"expected a function, got {progress!r}", source="progress")
    if isinstance(problem, (str, Path)):
        problem = _source(problem, None, None, DEFAULT_RESOLUTION, seed, None, None, reg)
    elif not isinstance(problem, TampProblem):
        raise InputError(f"expected what load_problem returns (or a domain), got {type(problem).__name__}",
                         source="problem")
    return solve_problem(problem, reg, strategy=spec, settings=given, checkers=list(checkers),
                         checker_settings=filled, feasibility=feasibility, time_limit=limit, seed=seed,
                         progress=progress)
