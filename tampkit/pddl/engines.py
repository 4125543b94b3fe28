"""unified-planning, imported without the cost of ConfigSpace (and through it SciPy) or networkx.

unified-planning 1.3 imports two packages at the top of its modules for names that a PDDL parse,
a model and a sequential validation never use:

* ConfigSpace, in `unified_planning.engines.engine`, for `ConfigurationSpace`, which only
  algorithm configuration (`Engine.get_configuration_space`) calls; importing it imports
  `scipy.stats`, most of a second of start-up. Upstream made that import lazy after 1.3.0
  (aiplan4eu/unified-planning pull request 744).
* networkx, in `unified_planning.model.problem` and `unified_planning.plans`, whose functions
  (causal graphs, partial-order plans) call it, and whose annotations name `networkx.DiGraph`;
  importing networkx imports all of its algorithms.

While unified-planning is imported and its environment made (whose engine factory imports every
installed planner integration, pyperplan's among them, which imports ConfigSpace too),
`import_engines` puts a stand-in under each name: a module whose attributes come from the real
package, imported the first time one is asked for, and a stand-in class for each name used at
import time, which makes real instances and answers isinstance and issubclass for the real class.
Afterwards the names are the real packages again for tampkit and everyone: `import networkx`
imports networkx, and the modules that bound the stand-in reach the real one through it.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from contextlib import contextmanager
from typing import Iterator

# the package, and the names unified-planning's modules read from it while they are imported
DEFERRED = {"ConfigSpace": ("ConfigurationSpace",), "networkx": ("DiGraph",)}


def _real(name: str) -> types.ModuleType:
    """The real package `name`, imported now if it is not yet."""
    module = sys.modules.get(name)
    if module is None or isinstance(module, _Deferred):
        if module is not None:
            del sys.modules[name]
        module = importlib.import_module(name)
    return module


class _Deferred(types.ModuleType):
    """A package while unified-planning is imported: any other name imports the real one."""

    def __getattr__(self, name: str):
        if name.startswith("__"):       # the import system's questions (__path__, __spec__): not a package
            raise AttributeError(name)
        return getattr(_real(self.__name__), name)


def _stand_in(package: str, name: str) -> type:
    """A class standing for package.name: calling it imports the package and makes a real one."""

    def real() -> type:
        return getattr(_real(package), name)

    meta = type(f"_Real{name}", (type,), {
        "__instancecheck__": lambda cls, obj: isinstance(obj, real()),
        "__subclasscheck__": lambda cls, sub: issubclass(sub, real()),
    })
    return meta(name, (), {"__new__": lambda cls, *args, **kwargs: real()(*args, **kwargs),
                           "__doc__": f"Stands for {package}.{name}: calling it imports {package}.",
                           "__module__": __name__})


# one stand-in class per name, so that every import of unified-planning binds the same ones
_CLASSES = {(package, name): _stand_in(package, name) for package, names in DEFERRED.items() for name in names}


@contextmanager
def _deferring() -> Iterator[None]:
    """The packages of DEFERRED (not yet imported, and installed) stand in for themselves for a while."""
    placed = []
    for package, names in DEFERRED.items():
        if package in sys.modules or importlib.util.find_spec(package) is None:
            continue
        module = _Deferred(package)
        for name in names:
            setattr(module, name, _CLASSES[package, name])
        sys.modules[package] = module
        placed.append((package, module))
    try:
        yield
    finally:
        for package, module in placed:
            if sys.modules.get(package) is module:
                del sys.modules[package]
            # a module that bound the stand-in module reaches the real package's classes through it;
            # one that bound a stand-in class by name keeps it
            for name in DEFERRED[package]:
                module.__dict__.pop(name, None)


def import_engines() -> None:
    """Import unified-planning's reader, model and engines and make its environment, without
    importing ConfigSpace or networkx."""
    if "unified_planning.engines" in sys.modules and "unified_planning.io" in sys.modules:
        from unified_planning.environment import get_environment

        get_environment()
        return
    with _deferring():
        import unified_planning.io  # noqa: F401
        import unified_planning.engines  # noqa: F401
        from unified_planning.environment import get_environment

        get_environment()


def sequential_validator():
    """unified-planning's sequential plan validator, made directly: the engine factory would import
    every installed planner (Fast Downward's, pyperplan's) to choose it."""
    import_engines()
    from unified_planning.engines.plan_validator import SequentialPlanValidator

    return SequentialPlanValidator()
