"""The motion checker: answers a pick or place query with a collision-free joint trajectory, or says why not.

pick  body in direction d: fails at once if a body stands on it ("loaded"). For each grasp
      candidate of d: the grasp configuration (IK, collision-free), the pre-grasp out along d, a
      straight-line approach between them, and an OMPL path from the current configuration (after
      backing the empty hand out, when that is free) to the pre-grasp.
      Trajectory: state.configuration ... pre-grasp ... grasp; attached None; grasp = the one used.
place the held body at target_pose: fails at once if the target intersects a body ("occupied") or
      no body would support it there ("unsupported"). Lift it straight up (when that is blocked,
      the path starts from the grasp: failing then is a "departure" failure), an OMPL path carrying it
      to the pre-place above the target, and a straight descent until it sits at target_pose.
      Trajectory: state.configuration ... place; attached = body; grasp = state.grasp.

Adaptive transfer: every straight segment clears the neighbouring bodies by `transfer_margin`
(the lift until the carried body's bottom is above every body whose footprint comes within the
margin of its own, the descent likewise at the target, a top approach with the fingertips above
the grasped body's neighbours, the empty hand's retreat above the bodies around it); the fixed
distances (`lift_distance`, `approach_distance`, `retreat_distance`) are minima.

Culprits (why a step is infeasible) are the movable bodies that block it: every body that an in-limit
IK answer collided with, that a straight segment hit, or (when no path was found) that the path
found with the movable bodies removed passes through: a union over the alternatives tried.
`failure.blocking` keeps them per alternative (the movable bodies that must all go for that
alternative to work; alternatives that also hit a static body or the robot are left out): the step
stays infeasible, for the alternatives sampled, while each of these sets has a body in place.

Every answer is deterministic per (run seed, query): the query's random numbers (IK restarts,
OMPL's seed) come from a generator seeded by the run seed and a stable hash of the query, so the
answer does not depend on which queries came before it. IK restarts are counted (`ik_attempts`),
straight segments are solved waypoint by waypoint, and path planning is budgeted in validity
checks (`planning_checks`, all grasp candidates together), so the answer does not depend on the
machine's load either; `planning_time` is only an outer wall-clock limit, and an answer it decided
says so (`details["wall_clock_limited"]`).

Every failure is a typed `Failure` (tampkit.core.failure) in `result.failure`. Its `kind` is the
furthest stage any alternative reached: "reach" (the target is beyond the arm's reach bound: no IK
tried), "ik" (no IK answer within the joint limits), "collision" (every in-limit IK answer collides; `failure.collisions`
names with what, static bodies included), "approach" (the straight approach or descent is blocked
or leaves the workspace), "departure" (the body cannot rise out of its slot), "loaded", "path" (no
path within the budget), "occupied", "unsupported", "start" (the start configuration is invalid)
and "hand" (holding the wrong thing); its `stage` is the part of the step: "grasp", "departure",
"transfer", "arrival", "occupied" or "start" (docs/learning.md: how each is learned).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import numpy as np

from tampkit.core import limits
from tampkit.core.errors import InputError
from tampkit.core.failure import Failure, FailureKind, Stage
from tampkit.core.feasibility import CheckerContext, FeasibilityQuery, FeasibilityResult
from tampkit.core.state import Configuration, Grasp, WorldState
from tampkit.core.settings import build, defaults_of
from tampkit.feasibility.settings import MotionSettings
from tampkit.motion.grasps import DIRECTIONS, grasp_candidates, pregrasp
from tampkit.motion.ik import cartesian_path, solve_ik
from tampkit.motion.planner import first_invalid, interpolate, plan_path, planner_class
from tampkit.core.geometry import Box, aabb_arrays, clearance_height, footprints_meet, footprints_meeting, rests_on
from tampkit.core.pose import Pose
from tampkit.world.tolerances import MAX_WAYPOINT_STEP
from tampkit.world.world import SELF, World

DEFAULTS = defaults_of(MotionSettings)   # deprecated: MotionSettings holds the defaults (kept for older code)


def _validate(settings: MotionSettings | Mapping[str, Any] | None) -> MotionSettings:
    """The checker's settings, checked (a mapping over the defaults too), and its planner known to OMPL."""
    s = build(MotionSettings, settings, "checkers.motion")
    planner_class(s.planner, key="checkers.motion.planner")   # an unknown name fails before any query
    return s


def query_seed(run_seed: int, query: FeasibilityQuery) -> int:
    """A 63-bit seed from the run seed and a stable hash of the query (order-independent)."""
    def r(values: Iterable[float]) -> tuple:
        return tuple(round(float(v), 9) + 0.0 for v in values)   # + 0.0 folds -0.0 into 0.0

    st = query.state
    key = (int(run_seed), query.kind, query.body, query.direction,
           r(query.target_pose.position), r(query.target_pose.orientation),
           tuple(sorted((b, r(p.position), r(p.orientation)) for b, p in st.poses.items())),
           r(st.configuration), st.held,
           None if st.grasp is None else (st.grasp.direction, r(st.grasp.body_in_hand.position),
                                          r(st.grasp.body_in_hand.orientation)))
    digest = hashlib.blake2b(repr(key).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big") >> 1


class _Failures:
    """What went wrong with the alternatives tried, for the reason and the culprits."""

    def __init__(self, movable: Iterable[str], exclude: Iterable[str]):
        self.movable = set(movable) - set(exclude)
        self.ik_collisions: set[str] = set()
        self.ik_attempted = 0
        self.ik_in_limit = 0
        self.ik_free = 0
        self.approach: set[str] = set()
        self.approach_failed = 0
        self.approach_unreachable = 0
        self.path_failed = 0
        self.path_messages: list[str] = []
        self.path_blockers: set[str] = set()
        self.first_path: tuple[Configuration, Configuration] | None = None   # for culprit analysis
        self.out_of_reach = 0       # candidates rejected by the reach bound (no IK tried)
        self.departure_failed = 0   # the body could not be lifted out of its slot
        self.departure: set[str] = set()
        self.alternatives: list[frozenset[str]] = []   # per alternative tried: every body it hit
        self.wall_clock = False     # a path search was cut short by wall time, not the check budget

    def blocking(self) -> list[list[str]]:
        """The alternatives that moving bodies could free: for each, the movable bodies that must all go.

        An alternative that hit a static body, the robot itself, or nothing nameable (out of
        reach, no path even without the movable bodies) stays blocked whatever moves: it is left out.
        """
        out = set()
        for hits in self.alternatives + ([frozenset(self.path_blockers)] if self.path_failed else []):
            if hits and hits <= self.movable:
                out.add(tuple(sorted(hits)))
        return [list(h) for h in sorted(out)]

    def kind(self) -> FailureKind:
        """The failure kind (see the module docstring): the furthest stage an alternative reached."""
        if self.path_failed:
            return FailureKind.PATH
        if self.departure_failed:
            return FailureKind.DEPARTURE
        if self.approach_failed or self.approach_unreachable:
            return FailureKind.APPROACH
        if self.ik_free == 0 and self.ik_in_limit > 0:
            return FailureKind.COLLISION
        if self.ik_in_limit == 0 and self.out_of_reach and not self.ik_tried:
            return FailureKind.REACH
        return FailureKind.IK

    @property
    def ik_tried(self) -> bool:
        return self.ik_attempted > 0

    def culprits(self) -> tuple[str, ...]:
        every = self.ik_collisions | self.approach | self.path_blockers | self.departure
        return tuple(sorted(every & self.movable))

    def reason(self) -> str:
        if self.ik_free == 0:
            if self.ik_in_limit == 0:
                if self.out_of_reach and not self.ik_tried:
                    return "target beyond the arm's reach"
                return "no IK solution within the joint limits"
            return "IK solutions collide with " + _names(self.ik_collisions)
        parts = []
        if self.path_failed:
            parts.append(self.path_messages[-1] if self.path_messages else "no path")
        if self.departure_failed:
            parts.append("the body cannot be lifted out of its slot"
                         + (" (blocked by " + _names(self.departure) + ")" if self.departure else ""))
        if self.approach_failed:
            parts.append("straight approach blocked" + (" by " + _names(self.approach) if self.approach else ""))
        if self.approach_unreachable:
            parts.append("straight approach out of reach")
        return "; ".join(parts) or "no trajectory"

    def approach_blocked(self, hit: frozenset[str] | None) -> None:
        """Record a straight approach (or descent) that failed: hit bodies, or out of reach (None)."""
        if hit is None:
            self.approach_unreachable += 1
        else:
            self.approach_failed += 1
            self.approach |= hit
            self.alternatives.append(frozenset(hit))


def _names(bodies: Iterable[str]) -> str:
    """Body names for a reason, self-collision last and spelled out."""
    names = sorted(b for b in bodies if b != SELF)
    return ", ".join(names + (["the robot itself"] if SELF in bodies else []))


@dataclass
class _Budget:
    """What path planning may still spend on one query: validity checks, and the wall-clock deadline."""

    checks: int
    deadline: float

    def seconds_left(self) -> float:
        return max(self.deadline - time.perf_counter(), 1e-3)


class _Validity:
    """The planner's state-validity test for one attachment; also names what an invalid state hits."""

    def __init__(self, world: World, attached: str | None, grasp: Grasp | None, ignore: Iterable[str] = ()):
        self.world, self.attached, self.grasp, self.ignore = world, attached, grasp, tuple(ignore)

    def __call__(self, q) -> bool:
        return self.world.is_valid(q, attached=self.attached, grasp=self.grasp, ignore=self.ignore)

    def hits(self, q) -> frozenset[str]:
        """The bodies q collides with under this test."""
        return self.world.collisions(q, attached=self.attached, grasp=self.grasp, ignore=self.ignore)


class MotionChecker:
    """IK + OMPL motion planning in a private pybullet world: the refining feasibility checker."""

    name = "motion"
    refines = True

    def __init__(self, context: CheckerContext):
        self.settings = _validate(context.settings)
        self.seed = int(context.seed)
        self.scene = context.scene
        self.world = World(context.scene, tolerance=self.settings.collision_tolerance)
        self._statics = None            # (scene, names, boxes, lower, upper) of the static bodies

    def close(self) -> None:
        """Release the pybullet client."""
        self.world.close()

    def use_scene(self, scene, seed: int | None = None) -> None:
        """Answer queries about another scene with the same robot (and run seed), without reloading the robot."""
        self.world.replace_bodies(scene)
        self.scene = scene
        if seed is not None:
            self.seed = int(seed)

    # -- entry point ----------------------------------------------------------------------------

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        """Answer one pick or place query (see the module docstring)."""
        t0 = time.perf_counter()
        if query.kind not in ("pick", "place"):
            raise InputError(f"motion checker: unknown action kind {query.kind!r} (expected pick or place)",
                             source=query.action or None)
        if query.body not in self.world.movable_names:
            raise InputError(f"motion checker: no movable body called {query.body!r}",
                             source=query.action or None)
        seed = query_seed(self.seed, query)
        rng = np.random.default_rng(seed)
        self.world.clear_contact_cache()       # no memory of earlier queries: order-independent answers
        if query.kind == "pick":
            if query.direction not in DIRECTIONS:
                raise InputError(f"motion checker: unknown grasp direction {query.direction!r}",
                                 source=query.action or None)
            result = self._pick(query, rng)
        else:
            result = self._place(query, rng)
        result.time = time.perf_counter() - t0
        result.details["seed"] = seed
        return result

    # -- helpers --------------------------------------------------------------------------------

    def _fail(self, reason: str, culprits: Iterable[str] = (), *, kind: FailureKind, stage: Stage,
              blocking: list[list[str]] | None = None, collisions: Iterable[str] = (),
              **details: Any) -> FeasibilityResult:
        return FeasibilityResult(False, self.name, probability=0.0, culprits=tuple(sorted(culprits)),
                                 reason=reason, details=details,
                                 failure=Failure(stage, kind, blocking, tuple(collisions)))

    def _failed(self, fails: "_Failures", stage: Stage) -> FeasibilityResult:
        return self._fail(fails.reason(), fails.culprits(), kind=fails.kind(), stage=stage,
                          blocking=fails.blocking(),
                          collisions=sorted(fails.ik_collisions | fails.approach),
                          wall_clock_limited=fails.wall_clock)

    def _line(self, start: Configuration, target: Pose, valid: "_Validity"
              ) -> tuple[list[Configuration] | None, frozenset[str] | None]:
        """A collision-free straight-line segment from start to the tool pose target, or (None, what it hit).

        What it hit is None when the line leaves the reachable workspace (no IK along it).
        """
        path = cartesian_path(self.world, start, target, step=self.settings.cartesian_step)
        if path is None:
            return None, None
        bad = first_invalid(path, valid, self.settings.check_resolution)
        if bad is not None:
            return None, valid.hits(bad[1])
        return path, frozenset()

    def _plan(self, start: Configuration, goal: Configuration, valid, budget: "_Budget",
              rng: np.random.Generator):
        s = self.settings
        lo, hi = self.world.joint_limits
        res = plan_path(start, goal, valid, lo, hi, planner=s.planner, time_limit=budget.seconds_left(),
                        seed=int(rng.integers(1, 2**31 - 1)), simplify=s.simplify,
                        max_step=min(s.interpolation or MAX_WAYPOINT_STEP, MAX_WAYPOINT_STEP),
                        check_step=s.check_resolution,
                        max_checks=max(1, budget.checks))
        budget.checks -= res.checks
        return res

    def _budget(self) -> "_Budget":
        # planning_time per query, and never past the solve's time_limit (a slow RRTstar query
        # would otherwise overrun it by its whole planning_time)
        end = min(time.perf_counter() + self.settings.planning_time, time.perf_counter() + limits.remaining())
        return _Budget(self.settings.planning_checks, end)

    def _path_blockers(self, start: Configuration, goal: Configuration, attached: str | None,
                       grasp: Grasp | None, keep: Iterable[str], rng: np.random.Generator) -> set[str]:
        """Movable bodies crossed by a path planned as if they were absent (bodies in keep stay)."""
        absent = [b for b in self.world.movable_names if b not in set(keep) and b != attached]
        if not absent:
            return set()        # the same planning problem that just failed: nothing to name, whatever it gave
        res = self._plan(start, goal, _Validity(self.world, attached, grasp, absent), self._budget(), rng)
        if not res.ok:
            return set()
        blockers: set[str] = set()
        for q in interpolate(res.path, self.settings.check_resolution):
            blockers |= self.world.collisions(q, attached=attached, grasp=grasp)
        return blockers - {SELF}

    def _start_problem(self, q0: Configuration, attached: str | None, grasp: Grasp | None
                       ) -> FeasibilityResult | None:
        if len(q0) != len(self.world.joint_indices):
            raise InputError(f"motion checker: configuration has {len(q0)} values, the robot "
                             f"{len(self.world.joint_indices)} joints")
        if not self.world.within_limits(q0, slack=1e-6):
            return self._fail("start configuration outside the joint limits", kind=FailureKind.START,
                              stage=Stage.START)
        hits = self.world.collisions(q0, attached=attached, grasp=grasp)
        if hits:
            return self._fail("start configuration collides with " + _names(hits),
                              hits & set(self.world.movable_names), kind=FailureKind.START, stage=Stage.START,
                              collisions=sorted(hits))
        return None

    # -- geometry of departure and arrival ------------------------------------------------------

    def _boxes(self, state: WorldState, exclude: Iterable[str], near: Box, margin: float) -> list[Box]:
        """The bodies of the state (static ones, and the movable ones standing somewhere) but those in
        exclude whose footprints come within margin of near's."""
        skip = set(exclude)
        if self._statics is None or self._statics[0] is not self.scene:
            # static bodies never move: their bounding boxes are computed once per scene
            boxes = [Box(b.half_extents, b.pose) for b in self.scene.bodies if not b.movable]
            names = [b.name for b in self.scene.bodies if not b.movable]
            self._statics = (self.scene, names, boxes, *aabb_arrays(boxes))
        _, names, boxes, lo, hi = self._statics
        nlo, nhi = near.aabb()
        out = [boxes[i] for i in footprints_meeting(lo, hi, nlo, nhi, margin + 1e-6) if names[i] not in skip]
        for b in self.scene.bodies:
            if b.movable and b.name not in skip and b.name in state.poses:
                out.append(Box(b.half_extents, state.poses[b.name]))
        return out

    def _rise(self, box: Box, bottom: float, state: WorldState, exclude: Iterable[str]) -> float:
        """How far to move straight up so that bottom clears every neighbour of box by the margin (at least lift_distance)."""
        s = self.settings
        # bodies entirely above the moving thing are overhead, not neighbours: rising to clear
        # them would run into them (a shelf over a box); the straight segment meets them instead
        beside = [o for o in self._boxes(state, exclude, box, s.transfer_margin) if o.bottom < box.top - 1e-6]
        near = clearance_height(box, beside, s.transfer_margin)
        need = near + s.transfer_margin - bottom
        return float(min(max(s.lift_distance, need), max(s.max_lift, s.lift_distance)))

    def _resting_on(self, body: str, pose: Pose, state: WorldState) -> list[str]:
        """The movable bodies that stand on body at pose (they would fall, or come along, if it were picked)."""
        below = Box(self.scene.body(body).half_extents, pose)
        return sorted(b for b, p in state.poses.items() if b != body
                      and rests_on(Box(self.scene.body(b).half_extents, p), below, _RESTING_GAP)
                      and footprints_meet(below, Box(self.scene.body(b).half_extents, p)))

    # -- pick -----------------------------------------------------------------------------------

    def _pick(self, query: FeasibilityQuery, rng: np.random.Generator) -> FeasibilityResult:
        s, w, st = self.settings, self.world, query.state
        if st.held is not None:
            return self._fail(f"the hand already holds {st.held}", kind=FailureKind.HAND, stage=Stage.START)
        on_top = self._resting_on(query.body, query.target_pose, st)
        if on_top:
            return self._fail(f"{', '.join(on_top)} stand(s) on {query.body}", on_top, kind=FailureKind.LOADED,
                              stage=Stage.DEPARTURE, blocking=[on_top])
        w.set_state(st)
        w.set_pose(query.body, query.target_pose)
        q0 = tuple(float(v) for v in st.configuration)
        problem = self._start_problem(q0, None, None)
        if problem is not None:
            return problem
        free = _Validity(w, None, None)
        # back the empty hand out first: after a place it still surrounds the released box, so it
        # rises until its lowest point clears the bodies around it
        prefix = [q0]
        if s.retreat_distance > 0:
            hand = w.hand_box(q0)
            rise = max(s.retreat_distance, self._rise(hand, hand.bottom, st, []))
            out, _ = self._line(q0, Pose((0.0, 0.0, rise)) * w.end_effector_pose(q0)
                                if self._hand_points_down(q0) else
                                pregrasp(w.end_effector_pose(q0), s.retreat_distance), free)
            if out is not None:
                prefix = out
        spec = self.scene.body(query.body)
        box = Box(spec.half_extents, query.target_pose)
        approach = s.approach_distance
        if query.direction == "+z":
            # the fingertips start above every neighbour of the body
            tips = box.top - min(s.grasp_depth, spec.half_extents[2])
            approach = max(approach, self._rise(box, tips, st, [query.body]))
        lift = self._rise(box, box.bottom, st, [query.body])
        fails = _Failures(w.movable_names, exclude=[query.body])
        budget = self._budget()
        for cand in grasp_candidates(spec.half_extents, query.direction, depth=s.grasp_depth,
                                     offset=s.grasp_offset, approach=approach):
            tool = cand.tool_pose(query.target_pose)
            if not w.may_reach(tool):
                fails.out_of_reach += 1
                continue
            fails.ik_attempted += 1
            ik = solve_ik(w, tool, rng, seeds=[q0], attempts=s.ik_attempts)
            fails.ik_in_limit += ik.in_limit
            fails.ik_collisions |= ik.blocking
            fails.alternatives.extend(ik.collisions)
            if ik.configuration is None:
                continue
            fails.ik_free += 1
            back, hit = self._line(ik.configuration, cand.pregrasp_pose(query.target_pose), free)
            if back is None:
                fails.approach_blocked(hit)
                continue
            # the grasp as achieved (IK is exact to ~1e-6 m, not 0): carrying the box from this
            # configuration then starts exactly where it stands, not microns inside its support
            held = Grasp(cand.grasp.direction, w.end_effector_pose(ik.configuration).inverse() * query.target_pose)
            approach_path = back[::-1]                 # pre-grasp ... grasp
            res = self._plan(prefix[-1], approach_path[0], free, budget, rng)
            if not res.ok:
                fails.path_failed += 1
                fails.path_messages.append(res.message)
                fails.wall_clock |= res.wall_clock_limited
                fails.first_path = fails.first_path or (prefix[-1], approach_path[0])
                continue
            traj = prefix + res.path[1:] + approach_path[1:]
            return FeasibilityResult(True, self.name, probability=1.0, trajectory=traj, attached=None,
                                     grasp=held, reason="",
                                     details={"grasp_candidate": cand.name, "path_status": res.status,
                                              "path_time": res.time, "path_checks": res.checks,
                                              "approach": approach, "lift": lift,
                                              "wall_clock_limited": res.wall_clock_limited})
        if fails.first_path and s.culprit_analysis:
            fails.path_blockers = self._path_blockers(*fails.first_path, None, None, [query.body], rng)
        kind = fails.kind()
        return self._failed(fails, {FailureKind.PATH: Stage.TRANSFER,
                                    FailureKind.DEPARTURE: Stage.DEPARTURE}.get(kind, Stage.GRASP))

    def _hand_points_down(self, q: Configuration) -> bool:
        """Whether the tool's approach axis points (roughly) down at q: a top grasp, left straight up."""
        z = _rotate_z(self.world.end_effector_pose(q).orientation)
        return z[2] < -0.9

    # -- place ----------------------------------------------------------------------------------

    def _place(self, query: FeasibilityQuery, rng: np.random.Generator) -> FeasibilityResult:
        s, w, st = self.settings, self.world, query.state
        body = query.body
        if st.held != body or st.grasp is None:
            return self._fail(f"placing {body} needs it in hand (the hand holds {st.held or 'nothing'})",
                              kind=FailureKind.HAND, stage=Stage.START)
        grasp = st.grasp
        w.set_state(st)
        blocked = w.body_collisions(body, query.target_pose)
        if blocked:
            return self._fail(f"target pose of {body} intersects " + ", ".join(sorted(blocked)),
                              blocked & set(w.movable_names), kind=FailureKind.OCCUPIED, stage=Stage.OCCUPIED,
                              collisions=sorted(blocked))
        spec = self.scene.body(body)
        there = Box(spec.half_extents, query.target_pose)
        if not any(rests_on(there, other, _RESTING_GAP) for other in self._boxes(st, [body], there, 0.0)):
            # never a floating release: a location on a body that is not where the location says
            return self._fail(f"nothing would support {body} at its target pose", kind=FailureKind.UNSUPPORTED,
                              stage=Stage.ARRIVAL, blocking=[])
        q0 = tuple(float(v) for v in st.configuration)
        problem = self._start_problem(q0, body, grasp)
        if problem is not None:
            return problem
        carry = _Validity(w, body, grasp)
        here = Box(spec.half_extents, w.end_effector_pose(q0) * grasp.body_in_hand)
        lift = self._rise(here, here.bottom, st, [body])
        fails = _Failures(w.movable_names, exclude=[body])
        # departure: straight up until the body clears its neighbours; if something is in the way,
        # the planner may still find a way out, but a failure then is a failure to leave the slot
        prefix = [q0]
        lifted, hit = self._line(q0, Pose((0.0, 0.0, lift)) * w.end_effector_pose(q0), carry)
        left_slot = lifted is not None
        if left_slot:
            prefix = lifted
        else:
            fails.departure |= set(hit or ())
        drop = self._rise(there, there.bottom, st, [body])
        up = Pose((0.0, 0.0, drop))
        tool = query.target_pose * grasp.body_in_hand.inverse()
        budget = self._budget()
        seeds = [q0]
        attempts_left = s.ik_attempts
        if not w.may_reach(tool):
            fails.out_of_reach += 1
            attempts_left = 0
        fails.ik_attempted += attempts_left > 0
        while attempts_left > 0:
            ik = solve_ik(w, tool, rng, seeds=seeds, attempts=attempts_left, attached=body, grasp=grasp)
            attempts_left -= ik.attempts
            seeds = []
            fails.ik_in_limit += ik.in_limit
            fails.ik_collisions |= ik.blocking
            fails.alternatives.extend(ik.collisions)
            if ik.configuration is None:
                break
            fails.ik_free += 1
            back, hit = self._line(ik.configuration, up * tool, carry)
            if back is None:
                fails.approach_blocked(hit)
                continue
            descent = back[::-1]
            res = self._plan(prefix[-1], descent[0], carry, budget, rng)
            if not res.ok:
                fails.path_failed += 1
                fails.path_messages.append(res.message)
                fails.wall_clock |= res.wall_clock_limited
                fails.first_path = (prefix[-1], descent[0])
                break      # another IK answer for the same pose rarely makes a path appear
            traj = prefix + res.path[1:] + descent[1:]
            return FeasibilityResult(True, self.name, probability=1.0, trajectory=traj, attached=body,
                                     grasp=grasp, details={"path_status": res.status, "path_time": res.time,
                                                           "path_checks": res.checks, "lift": lift,
                                                           "descent": drop,
                                                           "wall_clock_limited": res.wall_clock_limited})
        if fails.first_path and s.culprit_analysis:
            fails.path_blockers = self._path_blockers(*fails.first_path, body, grasp, [], rng)
        if fails.kind() is FailureKind.PATH:
            stage = Stage.TRANSFER if left_slot else Stage.DEPARTURE
        else:
            stage = Stage.ARRIVAL
        return self._failed(fails, stage)


def _rotate_z(q) -> tuple[float, float, float]:
    """The z axis of a frame with orientation q, in world coordinates."""
    x, y, z, w = q
    return (2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y))


_RESTING_GAP = 5e-3     # metres: a body whose bottom is this close above another's top stands on it

