"""Experiments: runners selected with +experiment=NAME, writing into their Hydra run directory."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class ExperimentSpec:
    """A registered experiment: run(cfg, out_dir) writes results.csv, summary.md and figures."""

    name: str
    run: Callable
    description: str = ""
    report: Callable | None = None     # report(out_dir): rebuild summary and figures from results.csv


def _builtin() -> list[ExperimentSpec]:
    from tampkit.experiments import sweep

    return sweep.SPECS


class _Lazy:
    def __iter__(self):
        return iter(_builtin())


BUILTIN_EXPERIMENTS = _Lazy()
