"""The final check of a plan: unified-planning's validator, then a dense geometric replay.

The framework (tampkit.tamp.solve) runs it on every plan a strategy returns as solved, whichever
strategy it is; a strategy may call verify_plan earlier, on any candidate, to learn from a failure.
Inside a solve, a plan verify_plan passed is not replayed again when the strategy returns exactly
those steps: the framework keeps the digests of what passed where the strategy's result cannot
reach, and compares the returned steps, not a flag the strategy sets.

What the replay holds a step to comes from the problem, not from the strategy: the kind, body and
grasp direction the scene's bindings give its action, and the target pose its symbolic location
gives; the strategy supplies only the motion (trajectory, attached body, grasp).
"""

from __future__ import annotations

import copy
import hashlib
import json
import time
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Iterator, Sequence

from tampkit.core import limits
from tampkit.core.errors import InputError
from tampkit.pddl.grounding import GroundAction
from tampkit.tamp.problem import TampProblem
from tampkit.core.plan import PlanStep


@dataclass(frozen=True)
class Verdict:
    """What the final check found about a plan; ok when neither check found a fault."""

    steps: tuple[PlanStep, ...]                     # the steps as checked (kind, body, direction, target: the problem's)
    symbolic: str = ""                              # why the validator refuses the plan ("" valid)
    geometric: tuple[str, ...] = ()                 # what the dense replay found
    validation_time: float = 0.0
    replay_time: float = 0.0
    reused: bool = False                            # the verdict of an identical plan checked earlier in this solve

    @property
    def ok(self) -> bool:
        """Whether the plan passed both checks."""
        return not self.symbolic and not self.geometric

    def reason(self, shown: int = 3) -> str:
        """The faults in one line (the first few)."""
        if self.symbolic:
            return f"unified-planning's validator refuses it: {self.symbolic}"
        more = f" (and {len(self.geometric) - shown} more)" if len(self.geometric) > shown else ""
        return "the dense replay found: " + "; ".join(self.geometric[:shown]) + more


def ground_actions(problem: TampProblem, steps: Sequence[PlanStep]) -> tuple[list[GroundAction], str]:
    """The ground actions the steps name, and "" (or the first step that names none)."""
    actions = []
    for i, s in enumerate(steps):
        try:
            actions.append(problem.task.action(s.text))
        except (KeyError, AttributeError, TypeError):
            text = getattr(s, "text", repr(s)) if isinstance(s, PlanStep) else repr(s)
            return actions, f"step {i} {text} is not a ground action of the problem"
    return actions, ""


def checked_steps(problem: TampProblem, steps: Sequence[PlanStep],
                  actions: Sequence[GroundAction]) -> tuple[list[PlanStep], list[str]]:
    """The steps with what the problem says of each action (kind, body, direction, target), and
    where the strategy's steps say otherwise."""
    iface = problem.interface
    if iface is None:
        return [copy.deepcopy(s) for s in steps], []
    out, faults = [], []
    state = iface.initial_state()
    for i, (s, a) in enumerate(zip(steps, actions)):
        kind, body, direction = iface.describe(a)
        try:
            q = iface.query(a, state)
        except InputError as exc:
            faults.append(f"step {i} {s.text}: {exc.detail}")
            return out, faults
        if (s.kind, s.body, s.direction) != (kind, body, direction):
            faults.append(f"step {i} {s.text}: the scene makes it kind {kind!r}, body {body!r}, direction "
                          f"{direction!r}; the step says {s.kind!r}, {s.body!r}, {s.direction!r}")
        out.append(PlanStep(s.action, tuple(s.args), kind, body, direction, copy.deepcopy(s.trajectory),
                            s.attached, s.grasp, q.target_pose if q is not None else None))
        state = iface.advance(q, state)
    return out, faults


def _check(problem: TampProblem, steps: Sequence[PlanStep]) -> Verdict:
    from tampkit.pddl.problem import validate_plan

    actions, unknown = ground_actions(problem, steps)
    if unknown:
        return Verdict(tuple(), symbolic=unknown)
    ok, why, dt = validate_plan(problem.task, actions)
    if not ok:
        return Verdict(tuple(), symbolic=why or "invalid", validation_time=dt)
    checked, faults = checked_steps(problem, steps, actions)
    if problem.scene is None or faults:
        return Verdict(tuple(checked), geometric=tuple(faults), validation_time=dt)
    from tampkit.world.replay import check_plan_document, scene_document

    limits.mark("re-checking a plan densely")
    t0 = time.perf_counter()
    try:
        plan = [s.to_json() for s in checked]
    except (TypeError, ValueError) as exc:       # a waypoint that is no number
        return Verdict(tuple(checked), geometric=(f"a trajectory that is not numbers ({exc})",), validation_time=dt)
    doc = {"plan": plan, "scene": scene_document(problem.scene)}
    # a fault here comes from the scene file (its document is built from it), not from a user's document
    geo = check_plan_document(doc, source=f"{problem.scene.path} (as the plan document's scene)")
    return Verdict(tuple(checked), geometric=tuple(geo), validation_time=dt, replay_time=time.perf_counter() - t0)


@dataclass
class _Session:
    problem: TampProblem
    passed: set[bytes] = field(default_factory=set)


_SESSION: ContextVar[_Session | None] = ContextVar("tampkit.tamp.verify.session", default=None)


def _digest(steps: Sequence[PlanStep]) -> bytes | None:
    try:
        text = json.dumps([s.to_json() for s in steps], sort_keys=True)
    except (TypeError, ValueError, AttributeError):
        return None
    return hashlib.sha256(text.encode()).digest()


def verify_plan(problem: TampProblem, steps: Sequence[PlanStep]) -> Verdict:
    """The validator's and the dense replay's verdict on a plan of problem (what strategies call)."""
    verdict = _check(problem, steps)
    session = _SESSION.get()
    if verdict.ok and session is not None and session.problem is problem:
        digest = _digest(steps)
        if digest is not None:
            session.passed.add(digest)
    return verdict


@contextmanager
def session(problem: TampProblem) -> Iterator[None]:
    """The framework's side of one solve: verify_plan records what passed, final_check reuses it."""
    token = _SESSION.set(_Session(problem))
    try:
        yield
    finally:
        _SESSION.reset(token)


def final_check(problem: TampProblem, steps: Sequence[PlanStep]) -> Verdict:
    """The check of a returned plan: verify_plan's verdict, reused where this session passed these exact steps."""
    session = _SESSION.get()
    if session is not None and session.problem is problem:
        digest = _digest(steps)
        if digest is not None and digest in session.passed:
            actions, unknown = ground_actions(problem, steps)
            checked, faults = checked_steps(problem, steps, actions)
            if not unknown and not faults:
                return Verdict(tuple(checked), reused=True)
    return _check(problem, steps)
