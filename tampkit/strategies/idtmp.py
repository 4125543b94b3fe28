"""IDTMP: iteratively deepened task and motion planning (Dantam et al.; the paper's Fig. 4 loop).

    loop:
        the SMT planner proposes a plan at the current horizon (deepening while unsat; where a
            horizon's proof runs over its budget, from a classical planner's bound: see
            planning/smt.py and docs/task-planner.md)
        screens (e.g. NFC) check every step of it in one batch; the first rejected step fails the
            plan, and what is learned from it is a soft constraint, together with the sibling
            steps the screen rejects from the same state (the body in its other directions, at
            its other locations); once audits have found a screen wrong, the refiner checks
            each plan it rejects as well. A rejection the planner confirms by geometry (a placing
            pose that meets the bodies the screen names) is learned as the refiner's failure
        the refiner (motion planner) checks its steps in order from the state each starts in,
            reusing prefixes refined before
        at the first infeasible step: a constraint goes back to the planner
            plan:     this prefix never again starts a plan
            state:    this action is never taken in exactly this symbolic state
            relevant: this action is never taken while the target and the culprit bodies are
                      where they were (far fewer solver calls; see the note below), generalised
                      by the failure's cause where the refiner names it (docs/learning.md):
                      a body that cannot leave its slot forbids the pick that took it there;
                      a target pose that intersects a body forbids every location of the body
                      that intersects it, at once
        a plan whose every step is feasible is verified (unified-planning's validator and a dense
            geometric replay) and returned
    before the search deepens past a horizon that the soft constraints made unsatisfiable, the
    refiner audits the likeliest screen rejections of that horizon (under state and plan
    generalisation only uncertain ones, unless the screens reject nearly everything or were
    found wrong already): one found feasible re-admits the others, all but those of steps an
    audit found the screens right about and those they were much surer of (screen_keep), and
    the horizon is searched again; a screen found wrong as often as right (and at least
    screen_distrust times) is switched off
    when the last horizon is exhausted, the soft constraints (the screens' verdicts) are lifted
    first: the actions the screens rejected are re-admitted, the refiner alone decides them from
    then on, and the search restarts from the shortest horizon with the refiner's constraints
    kept. If the last horizon is exhausted again, every constraint is cleared once and the search
    restarts with the screens switched off. A learned screen therefore only prunes: a problem it
    misjudges is still solved (completeness).

Without a scene (a purely symbolic problem) every plan is feasible and IDTMP is the SMT planner.

On soundness: a premise speaks of symbolic locations only. A `relevant` (or `state`) constraint
is exact when the failure does not depend on what the premise leaves out: the robot's
configuration before the step (a path, not IK, failed), the grasp in hand (a place), or the exact
pose of a box that stands at its start pose, which the grid location it is snapped to only
approximates. Otherwise the constraint may prune a feasible step; the clear at the last horizon is
what keeps the search complete.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from tampkit.core import limits
from tampkit.core.feasibility import FeasibilityQuery, FeasibilityResult
from tampkit.core.limits import LimitReached
from tampkit.core.plan import PlanStep, SolveResult, SolveStats
from tampkit.pddl.grounding import GroundAction
from tampkit.planning.smt import SmtPlanner
from tampkit.strategies.idtmp_learning import (Generalisation, confirmed_occupied, full_premise, lessons,
                                               relevant_premise)
from tampkit.strategies.scene_facts import stop_if_scene_forbids
from tampkit.tamp.pipeline import FeasibilityPipeline
from tampkit.tamp.problem import TampProblem
from tampkit.core.settings import build, defaults_of
from tampkit.strategies.settings import IdtmpSettings
from tampkit.tamp.strategy import STOP
from tampkit.tamp.verify import verify_plan

GENERALISATIONS = tuple(g.value for g in Generalisation)

DEFAULTS = defaults_of(IdtmpSettings)   # deprecated: IdtmpSettings holds the defaults (kept for older plugins)


def joint_probability(rejections: list[FeasibilityResult]) -> float | None:
    """The screens' p(feasible) that every step they rejected in a plan is feasible after all.

    The product over the rejections (the screens' answers taken as independent); None when one
    of them carries no probability.
    """
    joint = 1.0
    for r in rejections:
        if r.probability is None:
            return None
        joint *= float(r.probability)
    return joint


@dataclass
class _Failure:
    index: int                     # the failed step
    query: FeasibilityQuery
    result: FeasibilityResult
    atoms: frozenset[int]          # the symbolic state before the step
    screened: bool = False         # a screen's verdict (learned as a soft constraint)
    trace: list[frozenset[int]] | None = None   # the symbolic state before every step of the plan
    joint: float | None = None     # a screen's verdict: the product of p(feasible) over every step the
                                   # screens rejected in the plan (None where a screen gives no probability)
    sibling: bool = False          # a sibling's rejection: its plan is the prefix that ends at that step
    audited: bool = False          # a screen's verdict the refiner has audited
    lessons: list | None = None    # the refiner's lessons by cause, once learned (scene_facts reads them too)


@dataclass
class _Refined:
    query: FeasibilityQuery | None
    result: FeasibilityResult | None
    after: Any                     # WorldState after the step (None if it failed)


class Idtmp:
    """The IDTMP strategy; its settings: IdtmpSettings (tampkit.strategies.settings).

    A class to reuse and extend (docs/writing-a-strategy.md): a subclass overrides the hooks
    make_planner (the task planner), on_plan (called with every candidate plan's event) and
    verify (the check of a plan whose steps were all found feasible); stop() ends a solve at its
    next plan, as does a progress callback or on_plan that returns STOP.
    """

    name = "idtmp"
    settings_class: type = IdtmpSettings

    def __init__(self, settings: IdtmpSettings | Mapping[str, Any] | None = None, seed: int = 0):
        # the framework passes an IdtmpSettings (checked as composed); a mapping is checked here
        s = build(type(self).settings_class, settings, "strategy")
        self.settings = s
        self.seed = seed
        self._stopped = False
        self._audits = {"confirmed": 0, "falsified": 0, "inconclusive": 0}   # per solve (reset there)
        self._trusted, self._empty_horizons = 1.0, 0                          # likewise
        self._progress: Callable[[dict], Any] | None = None

    # -- the hooks a subclass overrides ------------------------------------------------------
    def make_planner(self, task):
        """The task planner this strategy drives (the SMT planner; `replan` swaps in a classical one).

        It offers next_plan(deadline), block_plan, forbid, deepen, readmit_here, k, max_horizon,
        proven_shortest, timed_out and stats, as tampkit.planning.smt.SmtPlanner does.
        """
        s = self.settings
        return SmtPlanner(task, max_horizon=int(s.max_horizon), seed=self.seed,
                          clear_at_last_horizon=bool(s.clear_at_last_horizon),
                          encoding=s.encoding, optimality=s.optimality,
                          proof_budget=int(s.proof_budget), tighten_budget=int(s.tighten_budget),
                          upper_bound_planner=s.upper_bound_planner,
                          recheck_screened=bool(s.recheck_screened),
                          pause_on_soft=int(s.screen_audits) > 0)

    def on_plan(self, event: dict) -> Any:
        """Called with every candidate plan the task planner proposes, once it is decided (see
        docs/writing-a-strategy.md for the keys); returns what the progress callback returns (STOP ends the solve)."""
        return self._progress(event) if self._progress is not None else None

    def stop(self) -> None:
        """End the solve at its next candidate plan, with no plan (safe to call from another thread)."""
        self._stopped = True

    def verify(self, problem: TampProblem, plan: list[GroundAction], steps: list[PlanStep],
               stats: SolveStats, notes: list[str]) -> bool:
        """Whether a plan whose every step was found feasible passes the final check (tampkit.tamp.verify).

        A plan the validator refuses is a bug (the task planner and the validator disagree), never
        a returned plan; one the dense replay refuses is blocked and the search goes on.
        """
        verdict = verify_plan(problem, steps)
        stats.validation_time += verdict.validation_time
        stats.verify_time += verdict.replay_time
        if verdict.symbolic:
            raise RuntimeError(f"the task planner and unified-planning's validator disagree: plan "
                               f"{[str(a) for a in plan]} is invalid: {verdict.symbolic}")
        if verdict.geometric:
            notes.append(f"dense replay rejected a plan: {verdict.geometric[0]}")
        return verdict.ok

    # -- the loop ----------------------------------------------------------------------------
    def solve(self, problem: TampProblem, pipeline: FeasibilityPipeline | None, deadline: float,
              progress: Callable[[dict], None] | None = None) -> SolveResult:
        """Plan, check, learn, until a verified plan is found or the limits are reached."""
        t_start = time.perf_counter()
        task = problem.task
        iface = problem.interface
        stats = SolveStats(parse_time=problem.parse_time, ground_time=problem.ground_time,
                           atoms=len(task.atoms), ground_actions=len(task.actions),
                           locations=len(problem.discretisation.locations) if problem.discretisation else 0)
        self._stopped = False
        self._progress = progress
        planner = self.make_planner(task)
        cache: dict[tuple[int, ...], _Refined] = {}
        cleared_seen = lifts_seen = 0
        audited_solution = False
        self._screens_on = True
        self._screened_here: list[tuple] = []  # (plan, screened failure) since the search reached this horizon
        self._unaudited: list[tuple] = []      # ... and every one so far, while not audited (see _audit_horizon)
        self._empty_horizons = 0               # horizons in a row exhausted under verdicts with no plan proposed
        self._audits = {"confirmed": 0, "falsified": 0, "inconclusive": 0}
        self._unaudited_horizons = 0           # horizons deepened past on confident screen rejections alone
        self._trusted = 1.0                    # the screens' p that every rejection so trusted is right
        # what the screens rejected, while it is a soft constraint: key -> (the planner's Forbid, p(feasible))
        self._soft: dict[tuple, tuple[Any, float | None]] = {}
        self._siblings: dict[tuple, list] = {}
        self._place_rejections: dict[tuple, int] = {}
        self._spotty = False                   # the screen rejects places spot by spot: no more place batches
        self._uncertain: dict[int, int] = {}   # uncertain screen rejections per ground action
        self._refiner_decides: set[int] = set()  # ground actions the screens no longer judge
        self._uncertain_confirmed: set[int] = set()  # ... and those an audit found the screens right about
        self._screens_right: set[int] = set()  # ground actions an audit found a screen's rejection of right
        self._lifted: dict[tuple, float | None] = {}   # verdicts an audit round re-admitted: key -> p
        self._task = task
        self._readmitted: set[tuple] = set()   # ... and once lifted: the refiner decides these alone
        self._screen_rejections = 0
        self._check_time = self._feasibility_in_check = 0.0   # interface time: the one less the other
        self._learn_time = self._encode_in_learn = 0.0
        self._wall_limited = 0                 # refiner answers that wall time, not a count, decided
        reason = ""
        steps: list[PlanStep] | None = None
        notes: list[str] = []
        if task.goal is False:
            reason = "the goal can never hold: relaxed reachability rules it out"
        try:
            while task.goal is not False:
                if self._stopped:
                    reason = f"stopped by the caller after {stats.plans_tried} candidate plan(s)"
                    break
                limits.mark(f"searching for a task plan at horizon {planner.k}")
                plan = planner.next_plan(deadline)
                if plan is None and getattr(planner, "paused", False):
                    # horizon k is exhausted while screens' verdicts are in force: before the search
                    # deepens, the refiner re-checks the likeliest of them (docs/learning.md)
                    limits.mark(f"auditing the screens at horizon {planner.k}")
                    found = self._audit_horizon(problem, pipeline, planner, cache, stats, deadline, notes)
                    if found is None:
                        reason = f"time limit reached while auditing the screens at horizon {planner.k}"
                        break
                    if found:
                        plan, steps = found
                        audited_solution = True
                        self._event(stats, planner, plan, "verified")
                        break
                    continue
                if plan is None:
                    reason = (f"time limit reached at horizon {planner.k}"
                              if planner.timed_out or time.perf_counter() > deadline
                              else f"no plan up to the maximum horizon {planner.max_horizon}")
                    break
                stats.plans_tried += 1
                if planner.stats.lifts != lifts_seen:
                    # The last horizon was exhausted with screens' verdicts in force: the actions they
                    # rejected are re-admitted, and the refiner decides them from now on.
                    lifts_seen = planner.stats.lifts
                    self._lifted = {}          # the refiner decides them all from now on
                    self._readmitted.update(self._soft)
                    if self._soft:
                        notes.append(f"horizon {planner.max_horizon} exhausted: {len(self._soft)} screen "
                                     "rejection(s) re-admitted, the refiner decides them")
                    self._soft = {}
                if planner.stats.cleared != cleared_seen:
                    # Constraints were cleared at the last horizon: plans excluded by an over-general
                    # premise or a blocked prefix come back, failed steps are asked again, and what the
                    # screens rejected is left to the refiner alone (a learned screen may prune, never
                    # make a solvable problem unsolvable).
                    cleared_seen = planner.stats.cleared
                    cache = {k: v for k, v in cache.items() if v.after is not None}
                    if pipeline is not None and pipeline.screens and self._screens_on:
                        self._screens_on = False
                        notes.append("learned constraints cleared at the last horizon: screens "
                                     f"{[c.name for c in pipeline.screens]} switched off, the refiner decides alone")
                if iface is None or pipeline is None:
                    steps = [PlanStep(a.name, a.args) for a in plan]
                    failure = None
                else:
                    limits.mark("checking a plan's steps")
                    outcome = self._check(problem, pipeline, plan, cache, stats, self._screens_on, deadline)
                    if isinstance(outcome, _Failure) and outcome.screened:
                        again = self._rejected_again(plan, outcome, pipeline)
                        if again or self._in_doubt():
                            # the screen keeps doubting the same step, or has been wrong lately: the
                            # refiner checks this plan too (a doubted step it finds feasible is the
                            # refiner's to decide from then on: _audit_plan)
                            step, at = plan[outcome.index].index, outcome.index
                            outcome = self._audit_plan(problem, pipeline, planner, plan, outcome, cache, stats,
                                                       deadline, notes)
                            if again and isinstance(outcome, _Failure) and outcome.index == at:
                                self._uncertain_confirmed.add(step)    # the screen was right about it
                    if outcome is None:
                        reason = f"time limit reached while refining a plan at horizon {planner.k}"
                        break
                    if isinstance(outcome, _Failure):
                        failure, steps = outcome, None
                    else:
                        failure, steps = None, outcome
                if failure is None:
                    assert steps is not None
                    verified = self.verify(problem, plan, steps, stats, notes)
                    self._event(stats, planner, plan, "verified" if verified else "refused", notes=notes)
                    if verified:
                        break
                    planner.block_plan(plan)
                    steps = None
                    continue
                self._learn(planner, plan, failure, iface)
                self._event(stats, planner, plan, "screened" if failure.screened else "infeasible", failure)
                if failure.screened:
                    self._screened_here.append((plan, failure))
                    self._unaudited.append((plan, failure))
                    self._learn_siblings(planner, plan, failure, iface, pipeline)
                else:
                    t_facts = time.perf_counter()
                    why = stop_if_scene_forbids(planner, problem, plan, failure, notes)
                    self._learn_time += time.perf_counter() - t_facts
                    if why is not None:
                        reason = why      # a step that only static bodies block, and the goal needs it
                        break
        except LimitReached as exc:
            # the encoding or the grounding of a motion query passed time_limit: the plan so far
            # is not verified, so no plan
            reason, steps = str(exc), None
        # statistics
        ps = planner.stats
        stats.solver_calls = ps.solver_calls
        stats.task_time = ps.solve_time + ps.encode_time + ps.upper_bound_time
        stats.encode_time, stats.solve_time = ps.encode_time, ps.solve_time
        stats.upper_bound_time = ps.upper_bound_time
        stats.interface_time = max(0.0, self._check_time - self._feasibility_in_check)
        stats.learn_time = max(0.0, self._learn_time - self._encode_in_learn)
        stats.horizon = planner.k if steps is None else len(steps)   # the deepest horizon searched
        stats.encoding = ps.encoding
        stats.proven_shortest = bool(steps is not None and planner.proven_shortest and not audited_solution)
        stats.upper_bound = ps.upper_bound
        stats.learned_constraints = ps.learned
        stats.cleared_constraints = ps.cleared
        stats.readmitted = ps.lifted
        stats.screen_rejections = self._screen_rejections
        stats.screen_audits = sum(self._audits.values())
        stats.screen_falsified = self._audits["falsified"]
        if self._unaudited_horizons:
            notes.append(f"the search deepened past {self._unaudited_horizons} horizon(s) on confident screen "
                         "rejections alone, none audited (strategy.screen_audit_floor)")
        if pipeline is not None:
            for c in pipeline.screens:
                st = pipeline.stats.get(c.name)
                if st:
                    stats.classifier_calls += st.calls
                    stats.feasibility_time += st.time
                    stats.screen_abstained += st.abstained
                    asked = st.calls - st.abstained
                    if asked >= 10 and st.rejected > 0.9 * asked:
                        notes.append(f"warning: screen {c.name!r} rejected {st.rejected} of the {asked} queries it "
                                     "answered on this problem: a degenerate model, or scenes unlike its "
                                     "training data? (tampkit check asks it one step at a time)")
            if pipeline.refiner is not None and pipeline.refiner.name in pipeline.stats:
                st = pipeline.stats[pipeline.refiner.name]
                stats.motion_calls = st.calls
                stats.motion_time = st.time
                stats.feasibility_time += st.time
        if self._wall_limited:
            # the deterministic budgets decide every other answer; these may differ on a loaded machine
            notes.append(f"{self._wall_limited} motion answer(s) were cut short by the wall-clock limit "
                         "(checkers.motion.planning_time), not by the deterministic budget "
                         "(planning_checks): the same seed may give another plan on a loaded machine")
        stats.total_time = time.perf_counter() - t_start   # solve() adds loading and set-up
        solved = steps is not None
        return SolveResult(solved, steps or [], stats, {}, "" if solved else reason, notes=notes)

    def _event(self, stats: SolveStats, planner, plan: list[GroundAction], outcome: str,
               failure: _Failure | None = None, notes: list[str] | None = None, **more: Any) -> None:
        """Tell on_plan how a candidate plan was decided; a STOP it returns ends the solve."""
        event = {"plans_tried": stats.plans_tried, "horizon": planner.k,
                 "solver_calls": planner.stats.solver_calls, "plan": [str(a) for a in plan], "outcome": outcome,
                 "step": failure.index if failure is not None else None,
                 "failed": str(plan[failure.index]) if failure is not None else None,
                 "checker": failure.result.checker if failure is not None else None,
                 "reason": failure.result.reason if failure is not None else
                 (notes[-1] if outcome == "refused" and notes else ""),
                 "culprits": list(failure.result.culprits) if failure is not None else [],
                 "probability": failure.result.probability if failure is not None else None,
                 **more}
        if self.on_plan(event) is STOP:
            self.stop()

    # -- verifying and auditing --------------------------------------------------------------

    def _rejected_again(self, plan: list[GroundAction], failure: _Failure, pipeline: FeasibilityPipeline) -> bool:
        """Whether this uncertain rejection of a step is its 3rd, 9th, 27th, ... (then it is audited).

        A screen unsure of a step (p(feasible) at least half its threshold) that rejects it plan
        after plan, each time beside bodies moved elsewhere, is learned around one premise at a
        time while the horizon still has plans; a confident rejection is never audited this way,
        nor a step an audit has already found the screen right about.
        """
        p = failure.result.probability
        beta = self._threshold(pipeline, failure.result.checker)
        index = plan[failure.index].index
        if p is None or p < beta / 2 or index in self._uncertain_confirmed:
            return False
        n = self._uncertain[index] = self._uncertain.get(index, 0) + 1
        while n % 3 == 0:
            n //= 3
        return n == 1 and self._uncertain[index] >= 3

    def _in_doubt(self) -> bool:
        """The audits have found the screens wrong too often to trust their rejections unchecked."""
        a = self._audits
        return a["falsified"] > 0 and a["confirmed"] < 4 * a["falsified"]

    def _threshold(self, pipeline: FeasibilityPipeline, checker: str) -> float:
        """The named screen's threshold beta: p(feasible) below it is a rejection (0.5 if it has none)."""
        screen = next((c for c in pipeline.screens if c.name == checker), None)
        return float(getattr(screen, "beta", 0.5))

    def suspect_screens(self, pipeline: FeasibilityPipeline) -> list[str]:
        """The screens that have rejected more than screen_suspect of the queries they answered on this problem.

        A screen that rejects nearly everything is more likely degenerate, or far from its training
        data, than right (the same test as the warning at the end of a solve, counted so far).
        """
        share = float(self.settings.screen_suspect)
        out = []
        for c in pipeline.screens:
            st = pipeline.stats.get(c.name)
            answered = st.calls - st.abstained if st is not None else 0
            if answered > 0 and st.rejected > share * answered:
                out.append(c.name)
        return out

    def _screens_doubted(self, pipeline: FeasibilityPipeline) -> bool:
        """Whether the screens' confident rejections lose their trust: an audit found one wrong, a
        screen is suspect, the rejections trusted so far are by the screens' own account likelier
        than screen_audit_floor x beta to hold a wrong one (many confident verdicts add up), or two
        horizons in a row were exhausted under their verdicts without a plan proposed."""
        floor = float(self.settings.screen_audit_floor)
        beta = max((self._threshold(pipeline, c.name) for c in pipeline.screens), default=0.5)
        return (self._audits["falsified"] > 0 or bool(self.suspect_screens(pipeline))
                or 1.0 - self._trusted >= floor * beta or self._empty_horizons >= 2)

    def audit_candidates(self, pipeline: FeasibilityPipeline, screened: list[tuple]) -> list[tuple]:
        """Which of a horizon's screen rejections ((plan, failure), likeliest first) may be audited.

        A plan is audited to find out whether it is feasible after all; by the screens' own
        account that is the chance that every step they rejected in it is feasible (joint). A
        confident rejection, joint below screen_audit_floor x the screen's threshold, is trusted:
        an audit would almost always confirm it, at the price of a refined plan (at threshold 0.5
        and floor 0.5: one rejected step at p 0.3 is audited, two at 0.4 and 0.3 are not). Every
        rejection is a candidate while a screen is suspect (it rejects nearly everything:
        suspect_screens), once an audit has found a screen wrong on this problem, once the
        rejections trusted so far are by the screens' own account likelier than the floor to hold
        a wrong one (1 - the product of 1 - joint over the horizons deepened past unaudited: many
        confident verdicts add up), and with screen_audit_floor 0 (the policy before the floor).

        Under `relevant` generalisation every rejection stays a candidate: there an audit also
        buys the refiner's lesson by cause (hitting sets of blockers, a departure, an occupied
        target), which can reach far wider than the screen's premise (the target and every body
        in its window); under `state` and `plan` the two lessons are the same constraint.
        """
        floor = float(self.settings.screen_audit_floor)
        if (floor <= 0.0 or self.settings.generalisation == Generalisation.relevant.value
                or self._screens_doubted(pipeline)):
            return list(screened)
        return [(plan, f) for plan, f in screened
                if f.joint is None or f.joint >= floor * self._threshold(pipeline, f.result.checker)]

    def _audit_plan(self, problem: TampProblem, pipeline: FeasibilityPipeline, planner, plan: list[GroundAction],
                    screened: _Failure, cache: dict, stats: SolveStats, deadline: float,
                    notes: list[str]) -> _Failure | list[PlanStep] | None:
        """The refiner's answer to a plan a screen rejected (at screened.index), counted as an audit.

        confirmed: the refiner fails the plan at the step the screen rejected; falsified: it finds
        that step feasible (the screen was wrong); inconclusive: an earlier step fails. After
        screen_distrust falsified audits outnumbering the confirmed ones, the screens are switched off.
        """
        outcome = self._check(problem, pipeline, plan, cache, stats, False, deadline)
        if outcome is None:
            return None
        if isinstance(outcome, _Failure):
            verdict = ("confirmed" if outcome.index == screened.index else
                       "inconclusive" if outcome.index < screened.index else "falsified")
        else:
            verdict = "falsified"
        self._audits[verdict] += 1
        if verdict == "confirmed":
            self._screens_right.add(plan[screened.index].index)
            self._restore(planner, plan[screened.index].index)
        if verdict == "falsified":
            # the screen was wrong about this step: the refiner's from now on, so one wrong verdict
            # is not asked, audited and counted against the screen again plan after plan
            self._refiner_decides.add(plan[screened.index].index)
        # the screen's verdict (step, checker, probability) and what the refiner found (refiner_*)
        found = outcome if isinstance(outcome, _Failure) else None
        self._event(stats, planner, plan, "audited", screened, verdict=verdict,
                    refiner_step=found.index if found is not None else None,
                    refiner_reason=found.result.reason if found is not None else "")
        a = self._audits
        distrust = int(self.settings.screen_distrust)
        if (self._screens_on and verdict == "falsified" and distrust and a["falsified"] >= distrust
                and a["falsified"] >= a["confirmed"]):
            self._screens_on = False
            names = [c.name for c in pipeline.screens]
            notes.append(f"warning: screens {names} switched off: the refiner found {a['falsified']} of their "
                         f"rejections feasible against {a['confirmed']} confirmed (strategy.screen_distrust)")
        return outcome

    def _audit_horizon(self, problem: TampProblem, pipeline: FeasibilityPipeline | None, planner,
                       cache: dict, stats: SolveStats, deadline: float, notes: list[str]):
        """At a horizon the screens' verdicts made unsatisfiable: audit the likeliest rejections.

        The rejected plans of this horizon with the highest p(feasible) at the rejected step (up
        to screen_audits, among audit_candidates) go to the refiner. Where those audits leave
        some of screen_audits and found nothing wrong, the likeliest sibling rejections learned
        with them (screen_siblings) take the rest: the planner never proposes a sibling, so a wrong
        one would otherwise stand until the last horizon (a body whose every grasp the screen
        rejects, one of them wrongly, kept from horizon to horizon). A feasible plan that passes
        verification is returned ((plan, steps)); if any rejection is falsified, the screens' verdicts
        are lifted but those _verdicts_kept keeps, and the horizon is searched again (the refiner
        decides what they rejected); otherwise the search deepens with the verdicts kept. Returns
        () when the search goes on, None at the deadline.
        """
        here, self._screened_here = self._screened_here, []
        falsified = False
        wrong: list[float] = []              # p(feasible) of the rejections found wrong here
        self._empty_horizons = 0 if here else self._empty_horizons + 1
        if not here and pipeline is not None and self._screens_on and self._empty_horizons >= 2:
            # no plan reached this horizon nor the one before: what makes them unsatisfiable can be
            # verdicts kept from earlier horizons, which no plan here proposes again; the likeliest
            # of those not audited yet, nor on steps found right, are audited here
            self._unaudited = [(plan, f) for plan, f in self._unaudited
                               if not f.audited and self._key(plan, f, problem.interface) in self._soft]
            here = [(plan, f) for plan, f in self._unaudited if plan[f.index].index not in self._screens_right]
        if pipeline is not None and self._screens_on:
            here.sort(key=lambda pf: -(pf[1].result.probability or 0.0))
            left, audited_any = int(self.settings.screen_audits), False
            for group in ([x for x in here if not x[1].sibling], [x for x in here if x[1].sibling]):
                if falsified or left <= 0:
                    break
                audited = self.audit_candidates(pipeline, group)[:left]
                left -= len(audited)
                audited_any |= bool(audited)
                for plan, screened in audited:
                    if plan[screened.index].index in self._refiner_decides:
                        continue              # an audit of this round found the step feasible: settled
                    screened.audited = True
                    outcome = self._audit_plan(problem, pipeline, planner, plan, screened, cache, stats, deadline,
                                               notes)
                    if outcome is None:
                        return None
                    if isinstance(outcome, _Failure):
                        if outcome.index > screened.index:
                            falsified = True
                            wrong.append(screened.result.probability or 0.0)
                        self._learn(planner, plan, outcome, problem.interface)
                        continue
                    falsified = True
                    wrong.append(screened.result.probability or 0.0)
                    if screened.sibling:
                        continue              # the rejected sibling is feasible: a prefix, not a plan to return
                    if self.verify(problem, plan, outcome, stats, notes):
                        return plan, outcome
                    planner.block_plan(plan)
            if here and not audited_any:
                self._unaudited_horizons += 1
                for _, f in here:
                    p = f.joint if f.joint is not None else f.result.probability
                    self._trusted *= 1.0 - (p if p is not None else 1.0)
        if falsified or not self._screens_on:
            keep = self._verdicts_kept(min(wrong) if wrong else None)
            lifted = [k for k in self._soft if k not in keep]
            self._readmitted.update(lifted)
            self._lifted.update((k, self._soft[k][1]) for k in lifted if k[0] == "forbid")
            self._soft = {k: v for k, v in self._soft.items() if k in keep}
            kept_forbids = {v[0] for v in self._soft.values()}
            planner.readmit_here(lambda fb: fb in kept_forbids)
            # the kept verdicts stay audit candidates at this horizon (those not audited yet)
            self._screened_here = [(plan, f) for plan, f in here
                                   if not f.audited and self._key(plan, f, problem.interface) in keep]
            if lifted:
                notes.append(f"horizon {planner.k}: {len(lifted)} screen rejection(s) re-admitted (an audit found a "
                             "rejected step feasible, or the screens are off): the refiner decides them"
                             + (f"; {len(keep)} kept (strategy.screen_keep)" if keep else ""))
        else:
            planner.deepen()
        return ()

    def _restore(self, planner, action: int) -> None:
        """An audit found a screen right about this step: its verdicts an audit round lifted stand again.

        Under `state`, one rejection is asked again in state after state (its view the same), and
        a round that found the screen wrong elsewhere re-admitted them all for the refiner to fail
        one by one. Restored soft, as they were; never a step the refiner decides.
        """
        if not self._screens_on or action in self._refiner_decides:
            return
        for key in [k for k in self._lifted if k[1] == action]:
            p = self._lifted.pop(key)
            self._readmitted.discard(key)
            self._soft[key] = (planner.forbid(key[1], key[2], soft=True), p)

    def _verdicts_kept(self, wrong_p: float | None) -> set[tuple]:
        """Which screen verdicts stay when an audit has found a screen wrong at p(feasible) wrong_p.

        One wrong verdict does not make the screen wrong about the steps audits found it right
        about, nor about rejections it was much surer of (p below strategy.screen_keep x wrong_p):
        those stay, soft as before (lifted at the last horizon); the rest go to the refiner. None
        stay once the screens are off, nor any of a step the refiner decides.
        """
        if not self._screens_on:
            return set()
        ratio = float(self.settings.screen_keep)
        return {k for k, (fb, p) in self._soft.items()
                if fb is not None and k[1] not in self._refiner_decides
                and (k[1] in self._screens_right
                     or (wrong_p is not None and p is not None and p < ratio * wrong_p))}

    # -- checking one plan -------------------------------------------------------------------
    def _check(self, problem: TampProblem, pipeline: FeasibilityPipeline, plan: list[GroundAction],
               cache: dict, stats: SolveStats, screens_on: bool = True,
               deadline: float | None = None) -> _Failure | list[PlanStep] | None:
        """The first failed step, or the refined steps; None when the deadline passes."""
        t0 = time.perf_counter()
        before = sum(st.time for st in pipeline.stats.values())
        try:
            return self._check_steps(problem, pipeline, plan, cache, stats, screens_on, deadline)
        finally:
            self._check_time += time.perf_counter() - t0
            self._feasibility_in_check += sum(st.time for st in pipeline.stats.values()) - before

    def _check_steps(self, problem: TampProblem, pipeline: FeasibilityPipeline, plan: list[GroundAction],
                     cache: dict, stats: SolveStats, screens_on: bool,
                     deadline: float | None) -> _Failure | list[PlanStep] | None:
        task, iface = problem.task, problem.interface
        assert iface is not None
        atoms = [task.init]
        for a in plan:
            atoms.append(task.apply(a, atoms[-1]))
        if pipeline.screens and screens_on:
            # The paper's IDTMP-NFC: only plans every screen accepts reach the motion planner. Every
            # step is asked at once (a learned screen scores them in one forward pass).
            state = iface.initial_state()
            queries = []
            for a in plan:
                q = iface.query(a, state)
                queries.append(q)
                state = iface.advance(q, state)
            rejections = pipeline.screen_all(queries)
            joint = joint_probability([r for _, r in rejections])
            for i, rejected in rejections:
                if confirmed_occupied(iface, queries[i], rejected):
                    # geometry, not a guess: learned as the refiner's failure would be
                    return _Failure(i, queries[i], rejected, atoms[i], trace=atoms)
                failure = _Failure(i, queries[i], rejected, atoms[i], screened=True, trace=atoms, joint=joint)
                if (self._key(plan, failure, iface) not in self._readmitted
                        and plan[i].index not in self._refiner_decides):
                    return failure
        stats.plans_refined += 1
        state = iface.initial_state()
        steps = []
        reuse = bool(self.settings.reuse_prefixes)
        for i, a in enumerate(plan):
            key = tuple(x.index for x in plan[: i + 1])
            entry = cache.get(key) if reuse else None
            if entry is None:
                if deadline is not None and time.perf_counter() > deadline:
                    return None
                q = iface.query(a, state)
                res = pipeline.refine(q) if q is not None else None
                if res is not None and res.details.get("wall_clock_limited"):
                    self._wall_limited += 1
                after = state if q is None else (iface.advance(q, state, res) if res.feasible else None)
                entry = _Refined(q, res, after)
                cache[key] = entry
            if entry.result is not None and not entry.result.feasible:
                assert entry.query is not None
                return _Failure(i, entry.query, entry.result, atoms[i], trace=atoms)
            kind, body, direction = iface.describe(a)
            if entry.result is None:
                steps.append(PlanStep(a.name, a.args, "other", trajectory=[list(state.configuration)]))
            else:
                r = entry.result
                steps.append(PlanStep(a.name, a.args, kind, body, direction,
                                      [list(q) for q in (r.trajectory or [])], r.attached,
                                      r.grasp.body_in_hand if r.grasp is not None else None,
                                      entry.query.target_pose if entry.query is not None else None))
            state = entry.after
        return steps

    def _key(self, plan: list[GroundAction], failure: _Failure, iface) -> tuple:
        """What a failure teaches, by generalisation mode: a blocked prefix, or (action, premise)."""
        mode = self.settings.generalisation
        if mode == "plan":
            return ("plan", tuple(a.index for a in plan[: failure.index + 1]))
        if mode == "state":
            premise = full_premise(iface, failure.atoms)
        else:
            premise = relevant_premise(iface, failure.atoms, failure.query, failure.result.culprits,
                                       plan[failure.index])
        return ("forbid", plan[failure.index].index, tuple(premise))

    def _learn(self, planner: SmtPlanner, plan: list[GroundAction], failure: _Failure, iface) -> None:
        t0 = time.perf_counter()
        encode0 = planner.stats.encode_time
        try:
            self._learn_constraints(planner, plan, failure, iface)
        finally:
            self._learn_time += time.perf_counter() - t0
            self._encode_in_learn += planner.stats.encode_time - encode0

    def _learn_constraints(self, planner: SmtPlanner, plan: list[GroundAction], failure: _Failure, iface) -> None:
        key = self._key(plan, failure, iface)
        if key[0] == "forbid" and not failure.screened and self.settings.generalisation == "relevant":
            # the refiner said which part of the step failed: learn by cause (idtmp_learning.lessons)
            failure.lessons = lessons(iface, plan, failure.index, failure.trace, failure.query, failure.result)
            for action, premise in failure.lessons:
                planner.forbid(action, premise)
            return
        fb = None
        if key[0] == "plan":
            planner.block_plan(key[1], soft=failure.screened)
        else:
            fb = planner.forbid(key[1], key[2], soft=failure.screened)
        if failure.screened:
            self._soft[key] = (fb, failure.result.probability)
            self._screen_rejections += 1

    def _learn_siblings(self, planner: SmtPlanner, plan: list[GroundAction], failure: _Failure, iface,
                        pipeline: FeasibilityPipeline) -> None:
        """A screen's rejection, generalised as far as the screen's own input reaches.

        A screen sees the body, where it is picked or placed, and the bodies around it: the same
        body picked in another direction, or placed at another location, from the same state is a
        sibling query it answers in the same batch (the directions are outputs of one forward pass).
        Every sibling the screens reject is learned at once, as the failed step is, so the planner
        does not propose them one plan at a time. Places' siblings are scored from the second
        rejection of the body's places in that direction on, until a batch finds most accepted.
        """
        if (self.settings.generalisation == "plan" or iface is None or not pipeline.screens
                or not self.settings.screen_siblings):
            return
        t0 = time.perf_counter()
        learn0, screen0 = self._learn_time, sum(st.time for st in pipeline.stats.values())
        action = plan[failure.index]
        kind, body, direction = iface.describe(action)
        if kind == "place":
            # a place has a sibling at every location: score them once the screen has rejected this
            # body's places in this direction again (a single rejection is often all there is), and
            # stop for good once a batch found most of them accepted (its rejections are spot by spot)
            seen = self._place_rejections[(body, direction)] = self._place_rejections.get((body, direction), 0) + 1
            if seen < 2 or self._spotty:
                return
        here = iface.location_of(action)
        q = failure.query
        siblings = []
        for a in self._sibling_actions(iface, kind, body, direction if kind == "place" else None):
            if a.index == action.index or (kind == "pick" and iface.location_of(a) != here):
                continue
            sq = iface.query(a, q.state)
            if sq is not None:
                siblings.append((a, sq))
        rejected = pipeline.screen_all([sq for _, sq in siblings]) if siblings else []
        if kind == "place" and len(rejected) < len(siblings) / 2:
            self._spotty = True
        for i, res in rejected:
            a, sq = siblings[i]
            sib = _Failure(failure.index, sq, res, failure.atoms, screened=True, trace=failure.trace,
                           joint=res.probability, sibling=True)
            prefix = [*plan[:failure.index], a]
            key = self._key(prefix, sib, iface)
            if key not in self._readmitted and key not in self._soft:
                self._learn(planner, prefix, sib, iface)
                # an audit candidate as the plan's own rejection is: no plan proposes a step that
                # was learned with its sibling, so the audits would never see a wrong one
                self._screened_here.append((prefix, sib))
                self._unaudited.append((prefix, sib))
        screened = sum(st.time for st in pipeline.stats.values()) - screen0
        self._check_time += time.perf_counter() - t0 - (self._learn_time - learn0)
        self._feasibility_in_check += screened

    def _sibling_actions(self, iface, kind: str, body: str, direction: str | None) -> list[GroundAction]:
        """The ground actions of this kind on body (with this grasp direction, if given), by index."""
        key = (kind, body, direction)
        found = self._siblings.get(key)
        if found is None:
            found = []
            for a in self._task.actions:
                k, b, d = iface.describe(a)
                if k == kind and b == body and (direction is None or d == direction):
                    found.append(a)
            self._siblings[key] = found
        return found
