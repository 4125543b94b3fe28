"""tampkit's built-in strategies, checkers, placement generators, domains and experiments, registered like any plugin's."""

from __future__ import annotations

from tampkit.plugins.hookspecs import hookimpl


@hookimpl
def tampkit_register_strategies() -> list:
    """IDTMP, and its loop on a classical planner (replan)."""
    from tampkit.strategies import idtmp, replan

    return [idtmp.SPEC, replan.SPEC]


@hookimpl
def tampkit_register_checkers() -> list:
    """The motion-planning checker and the learned screens (NFC, DVH)."""
    from tampkit.feasibility import learned, motion

    return [motion.SPEC, learned.NFC_SPEC, learned.DVH_SPEC]


@hookimpl
def tampkit_register_locations() -> list:
    """The placement generators: the grid discretiser and seeded random sampling."""
    from tampkit.world import locations

    return list(locations.SPECS)


@hookimpl
def tampkit_register_domains() -> list:
    """Every domain pack shipped in domains/."""
    from tampkit.domain_pack import shipped_domains

    return shipped_domains()


@hookimpl
def tampkit_register_experiments() -> list:
    """The experiment runners (conf/experiment/*.yaml select them with experiment.runner)."""
    from tampkit.experiments import datasets, learning, nfc_vs_dvh, random_unpack, sweep, threshold_sweep

    return [*sweep.SPECS, *datasets.SPECS, *learning.SPECS, *random_unpack.SPECS, *threshold_sweep.SPECS,
            *nfc_vs_dvh.SPECS]
