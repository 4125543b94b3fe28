"""unified-planning's engines, imported without the cost of ConfigSpace (and through it SciPy).

unified-planning 1.3 imports ConfigSpace at the top of `unified_planning.engines.engine` for one
name, `ConfigurationSpace`, which only algorithm configuration (`Engine.get_configuration_space`)
ever calls; importing ConfigSpace imports `scipy.stats`, most of a second of start-up. Upstream
made that import lazy after 1.3.0 (aiplan4eu/unified-planning pull request 744); until a release
carries it, `import_engines` binds that name to a class that imports the real ConfigSpace the
first time it is called or tested against. The binding lasts only while unified-planning's engines
package is imported and its environment made (whose engine factory imports every installed planner
integration, pyperplan's among them, which imports the same name): afterwards `import ConfigSpace`
is the real module, for tampkit and everyone.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types

_NAME = "ConfigSpace"


def _real() -> types.ModuleType:
    """The real ConfigSpace, imported now if it is not yet."""
    module = sys.modules.get(_NAME)
    if module is None or isinstance(module, _Deferred):
        if module is not None:
            del sys.modules[_NAME]
        module = importlib.import_module(_NAME)
    return module


class _RealClass(type):
    """isinstance and issubclass against the deferred name ask the real class."""

    def __instancecheck__(cls, obj: object) -> bool:
        return isinstance(obj, _real().ConfigurationSpace)

    def __subclasscheck__(cls, sub: type) -> bool:
        return issubclass(sub, _real().ConfigurationSpace)


class ConfigurationSpace(metaclass=_RealClass):
    """Stands for ConfigSpace.ConfigurationSpace: calling it imports ConfigSpace and makes a real one."""

    def __new__(cls, *args, **kwargs):
        return _real().ConfigurationSpace(*args, **kwargs)


class _Deferred(types.ModuleType):
    """ConfigSpace while unified-planning's engines are imported: any other name imports the real one."""

    def __getattr__(self, name: str):
        if name.startswith("__"):       # the import system's questions (__path__, __spec__): not a package
            raise AttributeError(name)
        return getattr(_real(), name)


def import_engines() -> None:
    """Import `unified_planning.engines` and make unified-planning's environment, without importing ConfigSpace."""
    if "unified_planning.engines" in sys.modules:
        from unified_planning.environment import get_environment

        get_environment()
        return
    deferred = None
    if _NAME not in sys.modules and importlib.util.find_spec(_NAME) is not None:
        deferred = _Deferred(_NAME)
        deferred.ConfigurationSpace = ConfigurationSpace  # type: ignore[attr-defined]
        sys.modules[_NAME] = deferred
    try:
        import unified_planning.engines  # noqa: F401
        from unified_planning.environment import get_environment

        get_environment()
    finally:
        if deferred is not None and sys.modules.get(_NAME) is deferred:
            del sys.modules[_NAME]


def sequential_validator():
    """unified-planning's sequential plan validator, made directly: the engine factory would import
    every installed planner (Fast Downward's, pyperplan's) to choose it."""
    import_engines()
    from unified_planning.engines.plan_validator import SequentialPlanValidator

    return SequentialPlanValidator()
