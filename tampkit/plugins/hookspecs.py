"""The hook specifications: tampkit's documented extension surface (pluggy project "tampkit").

A plugin is a module (or object) with functions marked ``@hookimpl`` that return lists of specs.
Third-party packages make it known through an entry point in the group ``tampkit``:

    [project.entry-points.tampkit]
    my_checker = "my_package.tampkit_plugin"

tampkit's own strategies, checkers, placement generators, domains and experiments register through these same hooks
(tampkit/plugins/builtins.py), so a plugin can do anything a built-in does.
"""

from __future__ import annotations

import pluggy

PROJECT = "tampkit"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def tampkit_register_strategies() -> list:
    """Return StrategySpec objects (tampkit.tamp.strategy): TAMP strategies selectable as strategy=NAME."""


@hookspec
def tampkit_register_checkers() -> list:
    """Return CheckerSpec objects (tampkit.feasibility.protocol): checkers usable in feasibility=NAME."""


@hookspec
def tampkit_register_locations() -> list:
    """Return LocationsSpec objects (tampkit.world.locations): placement generators usable as locations=NAME."""


@hookspec
def tampkit_register_domains() -> list:
    """Return DomainSpec objects (tampkit.domain_pack): PDDL domains loadable by name."""


@hookspec
def tampkit_register_experiments() -> list:
    """Return ExperimentSpec objects (tampkit.experiments): runners selectable with +experiment=NAME."""
