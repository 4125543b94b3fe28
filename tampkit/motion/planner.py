"""Joint-space motion planning with OMPL: the one place tampkit talks to OMPL.

The planner sees the world only through a state-validity callable (configuration -> bool), so it
knows nothing of pybullet. OMPL's motion checks are replaced by our own (`_SegmentValidator`): an
edge is valid if every configuration that the dense re-check, and a replay such as
`tampkit.world.replay.check_plan_document`, will visit on it is valid (no joint moves more than
`check_step` radians between them, after interpolation to `max_step`). The answer is re-checked
anyway before it is returned.

Reproducibility. OMPL draws every random number from RNG instances whose seeds come from one
process-wide seed generator; `ompl.util.RNG.setSeed` re-seeds that generator (OMPL logs an error
when it is called after the first RNG was made, but, as tested with OMPL 2.0.1, it still takes
effect for every RNG created afterwards). `plan_path` therefore sets the seed and then builds a
fresh state space, planner and simplifier under a process-wide lock, so that the same seed and the
same problem give the same path, in a fresh process and within one. This holds for the
single-threaded planners that stop at their first solution (RRTConnect, RRT, KPIECE1, BKPIECE1,
LBKPIECE1). PRM grows its roadmap while a second thread looks for a solution, and the optimising
planners (RRTstar, BITstar, PRMstar, FMT, ...) refine until the time limit: their answers depend on
timing. Simplification is OMPL's rope shortcutting, which has no time budget (deterministic).

Budgets. `max_checks` bounds the validity checks of one call (the direct try, planning and
shortcutting together): a count, so the answer does not depend on the machine's load. `time_limit`
is the outer safety limit in seconds; a result it cut short has status "timeout" (not "budget"),
so callers can say that wall time, not the deterministic budget, decided it.
"""
from __future__ import annotations

import functools
import math
import os
import threading
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from tampkit.core.errors import InputError

Configuration = tuple[float, ...]
Validity = Callable[[Sequence[float]], bool]

# Every OMPL outcome reaches the caller as a PathResult status, so OMPL's own console messages are
# noise for users ("start tree could not be initialized" when a contact within micrometres of the
# tolerance flips between two checks of one configuration). TAMPKIT_OMPL_LOG=warn|info|debug shows them.
_LEVELS = {"none": ou.LOG_NONE, "error": ou.LOG_ERROR, "warn": ou.LOG_WARN, "info": ou.LOG_INFO,
           "debug": ou.LOG_DEBUG}
ou.setLogLevel(_LEVELS.get(os.environ.get("TAMPKIT_OMPL_LOG", "none").lower(), ou.LOG_NONE))
_LOCK = threading.Lock()     # OMPL's seed generator is process-wide
_ATTEMPTS = 2     # plans from different seeds when the dense re-check fails


def available_planners() -> tuple[str, ...]:
    """Names of the OMPL geometric planners this OMPL build offers."""
    return tuple(sorted(n for n in dir(og) if isinstance(getattr(og, n), type)
                        and issubclass(getattr(og, n), ob.Planner)))


def planner_class(name: str, key: str = "planner") -> type:
    """The OMPL planner class called name; InputError (naming key) listing the valid names otherwise."""
    names = available_planners()
    if name not in names:
        raise InputError(f"unknown OMPL planner {name!r} (available: {', '.join(names)})", source=key)
    return getattr(og, name)


@dataclass
class PathResult:
    """A planning outcome: the path (first = start, last = goal) or why there is none."""

    path: list[Configuration] | None
    status: str             # "exact" | "direct" | "invalid start" | "invalid goal" | "budget" | "timeout" | "recheck failed"
    planner: str
    time: float
    message: str = ""
    checks: int = 0         # validity checks spent

    @property
    def wall_clock_limited(self) -> bool:
        """Whether wall time, not the check budget, ended the search (the answer may depend on load)."""
        return self.status == "timeout"

    @property
    def ok(self) -> bool:
        """Whether a path was found."""
        return self.path is not None


def interpolate(path: Sequence[Sequence[float]], max_step: float) -> list[Configuration]:
    """Insert straight-line waypoints so that no joint moves more than max_step between neighbours."""
    out: list[Configuration] = [tuple(float(v) for v in path[0])]
    for a, b in zip(path, path[1:]):
        n = steps_between(a, b, max_step)
        for k in range(1, n + 1):
            t = k / n
            out.append(tuple(float(x + t * (y - x)) for x, y in zip(a, b)))
    return out


def steps_between(a: Sequence[float], b: Sequence[float], max_step: float) -> int:
    """How many equal steps a straight joint-space segment needs so that no joint moves more than max_step."""
    return max(1, int(math.ceil(max(abs(y - x) for x, y in zip(a, b)) / max_step - 1e-12)))


def first_invalid(path: Sequence[Sequence[float]], is_valid: Validity, max_step: float
                  ) -> tuple[int, Configuration] | None:
    """The first (segment index, configuration) along path, densely interpolated, that is invalid; None if all valid."""
    if not is_valid(path[0]):
        return 0, tuple(path[0])
    for i, (a, b) in enumerate(zip(path, path[1:])):
        n = steps_between(a, b, max_step)
        for k in range(1, n + 1):
            t = k / n
            q = tuple(float(x + t * (y - x)) for x, y in zip(a, b))
            if not is_valid(q):
                return i, q
    return None


def plan_path(start: Sequence[float], goal: Sequence[float], is_valid: Validity,
              lower: Sequence[float], upper: Sequence[float], *, planner: str = "RRTConnect",
              time_limit: float = 1.0, seed: int = 1, simplify: bool = True,
              max_step: float | None = None, check_step: float = 0.01,
              try_direct: bool = True, max_checks: int | None = None) -> PathResult:
    """Plan a collision-free joint-space path from start to goal.

    is_valid: the only coupling with the world. planner: an OMPL geometric planner by name.
    time_limit: seconds for the whole call. seed: OMPL's seed (see the module docstring).
    simplify: shortcut the path (deterministic). max_step: if given, interpolate the answer so
    that no joint moves more than max_step between waypoints; otherwise the planner's vertices.
    check_step: resolution (radians per joint) of every motion check, OMPL's included.
    try_direct: first try the straight segment, which needs no planner at all.
    max_checks: the deterministic budget, in validity checks (None: time_limit alone).
    """
    cls = planner_class(planner)
    t0 = time.perf_counter()
    start = tuple(float(v) for v in start)
    goal = tuple(float(v) for v in goal)
    n = len(start)
    spent = [0]
    budget = float("inf") if max_checks is None else int(max_checks)
    user_valid = is_valid

    def is_valid(q) -> bool:   # noqa: F811 - the caller's test, counted
        spent[0] += 1
        return user_valid(q)

    def done(path: list[Configuration] | None, status: str, message: str = "") -> PathResult:
        return PathResult(path, status, planner, time.perf_counter() - t0, message, spent[0])

    def out_of_budget() -> bool:
        return spent[0] >= budget or time.perf_counter() - t0 >= time_limit

    def output(vertices: list[Configuration]) -> list[Configuration]:
        # the re-check runs on the waypoints returned, so that a replay which interpolates between
        # them the same way (as check_plan_document does) visits exactly the configurations checked
        return interpolate(vertices, max_step) if max_step else vertices

    if any(v < lo - 1e-6 or v > hi + 1e-6 for v, lo, hi in zip(start + goal, tuple(lower) * 2, tuple(upper) * 2)):
        return done(None, "out of bounds", "start or goal configuration outside the joint limits")
    # OMPL refuses states a rounding error outside its bounds ("start tree could not be initialized")
    start = tuple(min(max(v, lo), hi) for v, lo, hi in zip(start, lower, upper))
    goal = tuple(min(max(v, lo), hi) for v, lo, hi in zip(goal, lower, upper))
    if not is_valid(start):
        return done(None, "invalid start", "start configuration is in collision")
    if not is_valid(goal):
        return done(None, "invalid goal", "goal configuration is in collision")
    if try_direct:
        direct = output([start, goal])
        if first_invalid(direct, is_valid, check_step) is None:
            return done(direct, "direct")

    errors: list[BaseException] = []

    def checker(state) -> bool:
        # an exception must not cross into OMPL's C++ loop: remember it, call the state invalid
        try:
            return bool(is_valid(state[0:n]))
        except BaseException as exc:   # noqa: BLE001 - re-raised below
            errors.append(exc)
            return False

    def segment_valid(a: Sequence[float], b: Sequence[float]) -> bool:
        try:
            points = segment_samples(a, b, max_step, check_step)
            return all(is_valid(tuple(points[i].tolist())) for i in _coarse_to_fine(len(points)))
        except BaseException as exc:   # noqa: BLE001 - re-raised below
            errors.append(exc)
            return False

    def stopped() -> PathResult:
        if spent[0] >= budget:
            return done(None, "budget", message or f"no path within {max_checks} validity checks ({planner})")
        return done(None, "timeout", message or f"no path within the {time_limit:g} s wall-clock limit ({planner})")

    message = ""
    with _LOCK:
        for attempt in range(_ATTEMPTS):
            if out_of_budget():
                return stopped()
            level = ou.getLogLevel()
            ou.setLogLevel(ou.LOG_NONE)          # silence "random number generation already started"
            ou.RNG.setSeed(max(1, (int(seed) + 7919 * attempt) & 0x7FFFFFFF))
            ou.setLogLevel(level)
            space = ob.RealVectorStateSpace(n)
            bounds = ob.RealVectorBounds(n)
            for i in range(n):
                bounds.setLow(i, float(lower[i]))
                bounds.setHigh(i, float(upper[i]))
            space.setBounds(bounds)
            si = ob.SpaceInformation(space)
            si.setStateValidityChecker(checker)
            validator = _SegmentValidator(si, n, segment_valid)     # referenced until planning ends
            si.setMotionValidator(validator)
            si.setup()
            a, b = space.allocState(), space.allocState()
            for i in range(n):
                a[i], b[i] = start[i], goal[i]
            ss = og.SimpleSetup(si)
            ss.setStartAndGoalStates(a, b)
            ss.setPlanner(cls(si))
            status = ss.solve(ob.PlannerTerminationCondition(out_of_budget))
            if errors:
                raise errors[0]
            if status.getStatus() != ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION:
                return stopped()
            path = ss.getSolutionPath()
            if simplify:
                # rope shortcutting (twice) shortens about as well as simplifyMax here at a fifth of
                # the validity checks, and has no time budget, so it is deterministic
                simplifier = og.PathSimplifier(si)
                simplifier.ropeShortcutPath(path)
                simplifier.ropeShortcutPath(path)
                if errors:
                    raise errors[0]
            states = [tuple(float(s[i]) for i in range(n)) for s in path.getStates()]
            states[0], states[-1] = start, goal      # exact endpoints, not float round trips
            states = output(states)
            del validator
            # OMPL checked every edge at exactly these configurations; the re-check is a safety net
            # (contact depths within a few micrometres of the tolerance can flip between queries)
            if first_invalid(states, is_valid, check_step) is None:
                return done(states, "exact")
            message = f"{_ATTEMPTS} paths failed the dense re-check"
    return done(None, "recheck failed", message)


class _SegmentValidator(ob.MotionValidator):
    """OMPL's motion check, done at exactly the configurations the dense re-check (and a replay) visit."""

    def __init__(self, si: ob.SpaceInformation, n: int, segment_valid: Callable[[Sequence[float], Sequence[float]], bool]):
        super().__init__(si)
        self._n = n
        self._segment_valid = segment_valid

    def checkMotion(self, s1, s2, *rest) -> bool:   # noqa: N802 - OMPL's name
        return self._segment_valid(s1[0:self._n], s2[0:self._n])


def segment_samples(a: Sequence[float], b: Sequence[float], max_step: float | None, check_step: float
                    ) -> np.ndarray:
    """The configurations (m, joints) a dense check visits on segment a-b (b included, a not), after
    interpolation to max_step: the same floats, operation for operation, as interpolate and first_invalid."""
    vertices = np.array(interpolate([a, b], max_step) if max_step else [tuple(a), tuple(b)], np.float64)
    parts = []
    for x, y in zip(vertices, vertices[1:]):
        k = steps_between(x, y, check_step)
        parts.append(x + (np.arange(1, k + 1) / k)[:, None] * (y - x))
    return np.concatenate(parts)


@functools.lru_cache(maxsize=512)
def _coarse_to_fine(m: int) -> tuple[int, ...]:
    """Indices 0..m-1: the last, then the rest halving the stride, so that a collision anywhere is met early."""
    order, seen = [m - 1], {m - 1}
    stride = 1 << max(0, (m - 1).bit_length())
    while stride >= 1:
        for i in range(0, m, stride):
            if i not in seen:
                seen.add(i)
                order.append(i)
        stride //= 2
    return tuple(order)
