"""Experiments: runners selected with +experiment=NAME, writing into their Hydra run directory.

A runner receives a RunContext: the composed settings, its run directory and the plugin registry.
Runners are plugins (the built-ins register through the same hook as third parties), so they get
the registry from their caller instead of importing the module that loads plugins.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from omegaconf import DictConfig


@dataclass(frozen=True)
class RunContext:
    """What an experiment runner gets: settings, run directory, plugin registry."""

    cfg: DictConfig
    out_dir: Path
    registry: Any                     # tampkit.plugins.manager.Registry

    def compose(self, overrides: list[str]) -> DictConfig:
        """Settings composed anew from conf/config.yaml with overrides (e.g. one run of a sweep)."""
        from tampkit.config import compose

        return compose(list(overrides), self.registry)


@dataclass(frozen=True)
class ExperimentSpec:
    """A registered experiment: run(ctx: RunContext) -> exit status, writing into ctx.out_dir."""

    name: str
    run: Callable[[RunContext], int] | str   # or "module:attr", imported on first use
    description: str = ""
    report: Callable | str | None = None   # report(out_dir): rebuild summary and figures from results.csv (or "module:attr")
    # settings the runner varies itself (dotted keys): a resume may differ in these and nothing else
    varies: tuple[str, ...] = ()
    # whether its results are solves of the configured domain: the contents of the domain's files
    # are then part of the settings a resume must match
    solves: bool = False
