"""tampkit's built-in strategies, checkers, placement generators, domains and experiments, registered like any plugin's.

Each implementation is named as "module:attr" and imported the first time it is used: listing
the plugins or composing the settings imports none of them (a symbolic solve never imports the
motion checker's OMPL and pybullet, nor the learned checkers' numpy).
"""

from __future__ import annotations

from tampkit.plugins.hookspecs import hookimpl


@hookimpl
def tampkit_register_strategies() -> list:
    """IDTMP, and its loop on a classical planner (replan)."""
    from tampkit.strategies.settings import IdtmpSettings, ReplanSettings
    from tampkit.tamp.strategy import StrategySpec

    return [
        StrategySpec("idtmp", "tampkit.strategies.idtmp:Idtmp",
                     description="iteratively deepened TAMP: incremental SMT task planning + feasibility pipeline + "
                                 "learned constraints (plan / state / relevant generalisation)",
                     settings=IdtmpSettings),
        StrategySpec("replan", "tampkit.strategies.replan:Replan",
                     description="IDTMP's loop on a classical planner (Fast Downward via unified-planning): re-plans "
                                 "after each failure with the learned constraints compiled in as preconditions",
                     settings=ReplanSettings),
    ]


@hookimpl
def tampkit_register_checkers() -> list:
    """The motion-planning checker and the learned screens (NFC, DVH)."""
    from tampkit.core.feasibility import CheckerSpec
    from tampkit.feasibility.settings import LearnedSettings, MotionSettings

    return [
        CheckerSpec("motion", "tampkit.feasibility.motion:MotionChecker", refines=True,
                    description="IK with restarts + OMPL joint-space planning in pybullet: trajectories, or the "
                                "movable bodies that block the step",
                    settings=MotionSettings),
        CheckerSpec("nfc", "tampkit.feasibility.learned:nfc_factory", refines=False,
                    description="neural feasibility classifier on the object-centred depth image (the paper's NFC); "
                                "screens steps in one batched forward pass",
                    settings=LearnedSettings),
        CheckerSpec("dvh", "tampkit.feasibility.learned:dvh_factory", refines=False,
                    description="deep visual heuristic baseline on the desktop depth image (default: the shipped "
                                "0.8 x 0.6 m DVH)",
                    settings=LearnedSettings),
    ]


@hookimpl
def tampkit_register_locations() -> list:
    """The placement generators: the grid and seeded random sampling."""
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
    from tampkit.experiments import ExperimentSpec

    return [
        ExperimentSpec("sweep", "tampkit.experiments.sweep:run_sweep",
                       "solve over resolutions x seeds x variants (unpack_sweep, ...)",
                       # a row records its resolution and seed; quick=true and longer lists of
                       # resolutions or seeds only choose which rows to make
                       varies=("resolution", "seed", "quick", "experiment.resolutions",
                               "experiment.seeds", "experiment.quick"), solves=True),
        ExperimentSpec("make_dataset", "tampkit.experiments.datasets:run_make_dataset",
                       "generate a feasibility dataset (sharded, resumable, local cores or cluster jobs)"),
        ExperimentSpec("train", "tampkit.experiments.learning:run_train",
                       "train a learned feasibility checker (train_nfc, train_dvh)"),
        ExperimentSpec("evaluate", "tampkit.experiments.learning:run_evaluate",
                       "evaluate a learned checker on a dataset (evaluate_nfc, evaluate_dvh)"),
        ExperimentSpec("random_unpack", "tampkit.experiments.random_unpack:run_random_unpack",
                       "IDTMP and IDTMP-NFC on random Unpack scenes (the paper's Fig. 6)",
                       report="tampkit.experiments.random_unpack:rebuild",
                       # more scenes, or quick=true, only choose which rows to make
                       varies=("quick", "experiment.scenes", "experiment.quick")),
        ExperimentSpec("threshold_sweep", "tampkit.experiments.threshold_sweep:run_threshold_sweep",
                       "the learned screen's threshold beta: held-out rates and solves per beta",
                       report="tampkit.experiments.threshold_sweep:rebuild",
                       varies=("quick", "experiment.quick", "experiment.betas", "experiment.random_scenes")),
        ExperimentSpec("nfc_vs_dvh", "tampkit.experiments.nfc_vs_dvh:run_nfc_vs_dvh",
                       "the paper's Table I: NFC and both DVH sizes trained and evaluated on the same data",
                       report="tampkit.experiments.nfc_vs_dvh:rebuild",
                       varies=("experiment.models", "experiment.shipped")),
    ]
