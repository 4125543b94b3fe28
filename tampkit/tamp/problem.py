"""A TAMP problem assembled: PDDL parsed, the scene discretised into it, the task grounded."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

from tampkit.core import limits
from tampkit.pddl.grounding import GroundTask
from tampkit.pddl.problem import PddlProblem, load_problem
from tampkit.pddl.reader import import_unified_planning
from tampkit.tamp.interface import TaskMotionInterface
from tampkit.tamp.start_state import check_start_state
from tampkit.world.scene import Discretisation, Scene, discretise, initial_facts, load_scene


@dataclass
class TampProblem:
    """Everything a strategy needs about one problem; scene is None for symbolic problems."""

    name: str
    pddl: PddlProblem
    task: GroundTask
    scene: Scene | None = None
    discretisation: Discretisation | None = None
    interface: TaskMotionInterface | None = None
    resolution: float | None = None
    parse_time: float = 0.0
    ground_time: float = 0.0
    notes: list[str] = field(default_factory=list)
    startup_time: float = 0.0       # importing unified-planning on first use: not parse time
    startup_cpu_time: float = 0.0


@dataclass(frozen=True)
class ProblemSource:
    """A problem named but not yet loaded: its files and how its regions become locations.

    A solve given one loads it within its own time limit (what `tampkit solve` does); load() is
    build_problem with these arguments.
    """

    name: str
    domain_file: str
    problem_file: str
    scene_file: str | None = None
    resolution: float = 0.04
    seed: int = 0
    locations: Callable[[Scene], tuple[Any, dict]] | None = None   # scene -> (generator spec, settings)

    def load(self) -> TampProblem:
        """Parse, discretise and ground (within the current limits)."""
        return build_problem(self.name, self.domain_file, self.problem_file, self.scene_file, self.resolution,
                             self.locations, self.seed)


def build_problem(name: str, domain_file: str, problem_file: str, scene_file: str | None = None,
                  resolution: float | None = None, locations=None, seed: int = 0) -> TampProblem:
    """Parse, add the scene's locations and facts, ground; faults are InputErrors.

    locations: a function scene -> (LocationsSpec, settings) choosing the placement generator
    (default: the grid at resolution)."""
    t0 = time.perf_counter()
    scene = disc = None
    # the scene first: its size limits refuse a huge discretisation before any PDDL is read
    # (each check names the phase that starts: what a time limit, or the alarm, reports)
    if scene_file is not None:
        limits.check("loading the scene")
        scene = load_scene(scene_file)
        limits.check("discretising the regions")
        gen, settings = locations(scene) if locations is not None else (None, None)
        disc = discretise(scene, resolution if resolution is not None else 0.04, gen, settings, seed)
    limits.check("starting the PDDL reader")
    c0 = time.process_time()
    startup = import_unified_planning()
    startup_cpu = time.process_time() - c0
    limits.check("parsing the PDDL")
    pddl = load_problem(domain_file, problem_file)
    if scene is not None:
        limits.check("adding the locations to the PDDL problem")
        pddl.add_objects(sorted(disc.locations), scene.bindings.location_type,
                         source=f"{scene.path}: bindings.location_type")
        for key, facts in initial_facts(scene, disc).items():
            limits.check("adding the locations' facts")
            pddl.add_facts(facts, source=f"{scene.path}: {key}")
    t1 = time.perf_counter()
    limits.check("grounding")
    task = pddl.ground()
    t2 = time.perf_counter()
    limits.check("connecting the task to the scene")
    interface = TaskMotionInterface(task, scene, disc) if scene is not None else None
    notes = list(pddl.notes)
    if scene is not None:
        limits.check("checking the start state")
        notes.extend(check_start_state(scene, disc, task))
    # grounding's time includes connecting the task to the scene and checking the start state
    return TampProblem(name, pddl, task, scene, disc, interface,
                       disc.resolution if disc else None, t1 - t0 - startup, time.perf_counter() - t1, notes,
                       startup, startup_cpu)
