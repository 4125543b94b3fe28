"""A composed config (conf/config.yaml with overrides) as calls of the plain-Python solve.

The adapter that `tampkit solve`, `tampkit check` and the experiments share: it reads the settings
and hands them, as plain values, to tampkit.tamp.solve (the code under tampkit.api). Nothing here
decides anything a solve does. The plugin registry is an argument: experiments are plugins.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from omegaconf import DictConfig

from tampkit.config import location_choice, plain, settings_object, strategy_settings
from tampkit.domain_pack import DomainSpec, resolve_problem_file
from tampkit.core.errors import InputError
from tampkit.core.limits import SizeLimits
from tampkit.tamp.problem import ProblemSource, TampProblem
from tampkit.core.plan import SolveResult
from tampkit.tamp.solve import load_source, solve_problem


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


def source(cfg: DictConfig, reg) -> ProblemSource:
    """The problem the settings name, not yet loaded."""
    spec, problem_file, scene_file = resolve_domain(cfg, reg)
    return ProblemSource(spec.name, spec.domain, problem_file, scene_file, float(cfg.resolution), int(cfg.seed),
                         lambda scene: location_choice(cfg, scene.locations, reg))


def load(cfg: DictConfig, reg) -> TampProblem:
    """The problem the settings name, parsed, discretised and grounded, within time_limit and the size limits.

    Inside a solve the solve's deadline applies; called alone (a sweep loading once for its runs,
    `tampkit check`), time_limit counts from this call.
    """
    return load_source(source(cfg, reg), float(cfg.time_limit), size_limits(cfg))


def solve_arguments(cfg: DictConfig, reg) -> dict[str, Any]:
    """The keyword arguments of tampkit.tamp.solve.solve_problem that the settings give: the strategy's
    and the checkers' settings as objects of their dataclasses (the top-level shortcuts applied)."""
    name = str(cfg.strategy.name)
    pipeline = list(plain(cfg.feasibility.pipeline))
    asked = set(pipeline) | {"motion"}            # the motion checker: the refiner a pipeline without one gets
    checkers = {n: settings_object(reg.get("checkers", n, key=f"checkers.{n}").settings, values, f"checkers.{n}")
                for n, values in (plain(cfg.checkers) or {}).items() if n in asked}
    return {"strategy": name, "settings": strategy_settings(cfg, reg), "checkers": pipeline,
            "checker_settings": checkers, "feasibility": str(cfg.feasibility.name),
            "time_limit": float(cfg.time_limit), "seed": int(cfg.seed), "size_limits": size_limits(cfg)}


def solve(cfg: DictConfig, reg, progress: Callable[[dict], Any] | None = None,
          problem: TampProblem | None = None, started: float | None = None) -> SolveResult:
    """Solve the problem the settings name (or problem, loaded from them before) with registry reg's plugins.

    time_limit counts from started (a time.perf_counter() value; default: now) and bounds every
    phase, loading included.
    """
    return solve_problem(problem if problem is not None else source(cfg, reg), reg, progress=progress,
                         started=started, **solve_arguments(cfg, reg))
