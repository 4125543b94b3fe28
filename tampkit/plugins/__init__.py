"""Plugins: hook specifications, the plugin manager and the registration of the built-ins.

The one import a plugin author needs: ``from tampkit.plugins import hookimpl, CheckerSpec, ...``
gives the hook marker and every spec class with the types its hook works with. The spec classes
are imported when first named here, so that `import tampkit.plugins` stays light.
"""

from __future__ import annotations

import importlib

from tampkit.plugins.hookspecs import hookimpl

# name -> the module that defines it (the documented import path)
_EXPORTS = {
    "CheckerSpec": "tampkit.core.feasibility",
    "CheckerContext": "tampkit.core.feasibility",
    "FeasibilityChecker": "tampkit.core.feasibility",
    "FeasibilityQuery": "tampkit.core.feasibility",
    "FeasibilityResult": "tampkit.core.feasibility",
    "check_all": "tampkit.core.feasibility",
    "Failure": "tampkit.core.failure",
    "FailureKind": "tampkit.core.failure",
    "Stage": "tampkit.core.failure",
    "WorldState": "tampkit.core.state",
    "Grasp": "tampkit.core.state",
    "Configuration": "tampkit.core.state",
    "Pose": "tampkit.core.pose",
    "StrategySpec": "tampkit.tamp.strategy",
    "STOP": "tampkit.tamp.strategy",
    "TampProblem": "tampkit.tamp.problem",
    "PlanStep": "tampkit.core.plan",
    "SolveResult": "tampkit.core.plan",
    "SolveStats": "tampkit.core.plan",
    "InputError": "tampkit.core.errors",
    "LocationsSpec": "tampkit.world.locations",
    "LocationContext": "tampkit.world.locations",
    "Location": "tampkit.world.locations",
    "DomainSpec": "tampkit.domain_pack",
    "ExperimentSpec": "tampkit.experiments",
    "RunContext": "tampkit.experiments",
    "Registry": "tampkit.plugins.manager",
    "registry": "tampkit.plugins.manager",
    "Lazy": "tampkit.plugins.lazy",
}

__all__ = ["hookimpl", *_EXPORTS]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'tampkit.plugins' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
