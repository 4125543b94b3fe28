"""What a solve returns: the plan (symbolic steps with trajectories), statistics, the plan document."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from tampkit.core.pose import Pose


@dataclass
class PlanStep:
    """One step of a plan: the ground action and, for picks and places, its motion."""

    action: str
    args: tuple[str, ...]
    kind: str = "other"                       # "pick" | "place" | "other"
    body: str | None = None
    direction: str | None = None
    trajectory: list[list[float]] = field(default_factory=list)
    attached: str | None = None
    grasp: Pose | None = None
    # where the task planner's step puts the body (a place) or finds it (a pick), from the symbolic
    # location and not from the checker: the final check holds the trajectory to it
    target: Pose | None = None

    @property
    def text(self) -> str:
        """The step as PDDL: (action arg ...)."""
        return "(" + " ".join((self.action, *self.args)) + ")"

    def to_json(self) -> dict:
        """The plan document's form of the step."""
        return {"action": self.action, "args": list(self.args), "kind": self.kind, "body": self.body,
                "direction": self.direction,
                "trajectory": [[float(v) for v in q] for q in self.trajectory],
                "attached": self.attached,
                "grasp": self.grasp.to_json() if self.grasp is not None else None,
                **({"target": self.target.to_json()} if self.target is not None else {})}


@dataclass
class SolveStats:
    """Statistics of one solve (the plan document's names, docs/plan-document.md; times in seconds)."""

    total_time: float = 0.0
    cpu_time: float = 0.0             # total_time's span in CPU seconds of this process (load-independent)
    task_time: float = 0.0
    motion_time: float = 0.0
    feasibility_time: float = 0.0
    solver_calls: int = 0
    motion_calls: int = 0
    classifier_calls: int = 0
    plans_tried: int = 0
    plans_refined: int = 0
    horizon: int = 0
    parse_time: float = 0.0
    ground_time: float = 0.0
    validation_time: float = 0.0      # unified-planning's validator
    verify_time: float = 0.0          # the dense geometric replay of a found plan
    encode_time: float = 0.0          # the task planner's encoding (part of task_time)
    solve_time: float = 0.0           # its solver calls
    upper_bound_time: float = 0.0     # a classical planner's run for an upper bound (the rest of task_time)
    setup_time: float = 0.0           # building the strategy and the feasibility pipeline (models, physics)
    interface_time: float = 0.0       # following plans through the geometry: queries, world states
    learn_time: float = 0.0           # turning failures into constraints (premises, lessons)
    other_time: float = 0.0           # the rest of total_time (set-up, results)
    learned_constraints: int = 0
    cleared_constraints: int = 0
    screen_rejections: int = 0        # plans failed by a screen (soft constraints learned)
    readmitted: int = 0               # screen rejections re-admitted (falsified audits, the last horizon)
    screen_abstained: int = 0         # queries a screen passed to the refiner unanswered (outside its training)
    screen_audits: int = 0            # screen rejections the refiner re-checked
    screen_falsified: int = 0         # ... and found feasible (the screen was wrong)
    atoms: int = 0
    ground_actions: int = 0
    locations: int = 0
    encoding: str = ""                # the task planner's encoding (or classical planner)
    proven_shortest: bool = False     # no shorter plan exists under the constraints then in force
    upper_bound: int | None = None    # a classical planner's plan length, where one was asked

    def to_json(self) -> dict:
        """All statistics as a flat dict."""
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in asdict(self).items()}


@dataclass
class SolveResult:
    """A plan (or the reason there is none), its statistics and what produced it."""

    solved: bool
    steps: list[PlanStep]
    stats: SolveStats
    problem: dict[str, Any]                   # domain, problem file, resolution, seed, strategy, feasibility
    reason: str = ""
    scene: dict[str, Any] | None = None       # the plan document's scene section
    notes: list[str] = field(default_factory=list)
    checkers: dict[str, dict] = field(default_factory=dict)   # per checker: calls, rejected, time

    def headline(self) -> str:
        """The one line that says what came of the solve (what `tampkit solve --quiet` prints)."""
        return next(line for line in self.text().splitlines() if line.startswith(("solved ", "no plan for ")))

    def text(self) -> str:
        """The plan and statistics as `tampkit solve` prints them."""
        p, s = self.problem, self.stats
        head = f"{p['domain']}"
        if p.get("pddl_domain") and p["pddl_domain"] != p["domain"]:
            head += f" [PDDL domain {p['pddl_domain']}]"
        if p.get("resolution"):
            where = (f"resolution {p['resolution']} m" if p.get("locations") in (None, "grid")
                     else f"{p['locations']} locations")
            gen = f", {p['generalisation']} generalisation" if p.get("generalisation") else ""
            head += f" ({where}, seed {p['seed']}, {p['strategy']} + {'/'.join(p['pipeline'])}{gen})"
        else:
            head += f" (seed {p['seed']}, {p['strategy']}, symbolic)"
        # one line per distinct note: a search that rejects many plans for one reason says so once
        counts: dict[str, int] = {}
        for n in self.notes:
            counts[n] = counts.get(n, 0) + 1
        lines = [f"note: {n}" + (f" ({k} times)" if k > 1 else "") for n, k in counts.items()]
        if self.solved:
            lines.append(f"solved {head} in {s.total_time:.2f} s")
            if s.proven_shortest:
                length = "proven shortest"
            elif s.encoding.startswith("classical"):
                length = "not proven shortest: a satisficing classical planner"
            else:
                length = "not proven shortest: a proof ran over strategy.proof_budget"
            lines.append(f"plan ({len(self.steps)} actions, {length}):")
            for i, st in enumerate(self.steps, 1):
                extra = ""
                if st.kind != "other":
                    extra = f"   [{st.kind} {st.body} {st.direction}, {len(st.trajectory)} waypoints]"
                lines.append(f"  {i:3d}. {st.text}{extra}")
        else:
            lines.append(f"no plan for {head}: {self.reason}")
        lines.append("statistics:")
        rows = [("total_time", f"{s.total_time:.3f} s"), ("task_time", f"{s.task_time:.3f} s"),
                ("motion_time", f"{s.motion_time:.3f} s"), ("feasibility_time", f"{s.feasibility_time:.3f} s"),
                ("solver_calls", s.solver_calls), ("motion_calls", s.motion_calls),
                ("classifier_calls", s.classifier_calls), ("plans_tried", s.plans_tried),
                ("plans_refined", s.plans_refined), ("horizon", s.horizon),
                ("encoding", s.encoding or "-"),
                ("parse+ground", f"{s.parse_time:.3f} + {s.ground_time:.3f} s"),
                ("other phases", f"set-up {s.setup_time:.3f}, interface {s.interface_time:.3f}, "
                                 f"learning {s.learn_time:.3f}, validation {s.validation_time:.3f}, "
                                 f"replay {s.verify_time:.3f}, rest {s.other_time:.3f} s"),
                ("atoms / ground actions", f"{s.atoms} / {s.ground_actions}")]
        if s.locations:
            rows.append(("locations", s.locations))
        if s.screen_audits or s.screen_abstained:
            rows.append(("screens", f"{s.screen_rejections} rejections, {s.screen_audits} audited "
                                    f"({s.screen_falsified} found feasible), {s.screen_abstained} abstained"))
        for name, c in sorted(self.checkers.items()):
            rows.append((f"checker {name}", f"{c['calls']} calls, {c['rejected']} rejected, {c['time']:.3f} s"))
        lines.extend(f"  {k:24s} {v}" for k, v in rows)
        return "\n".join(lines)

    def document(self) -> dict:
        """The plan document (docs/plan-document.md; its JSON Schema: tampkit/world/plan_document.schema.json)."""
        doc = {"solved": self.solved, "problem": self.problem,
               "plan": [s.to_json() for s in self.steps], "stats": self.stats.to_json()}
        if not self.solved:
            doc["reason"] = self.reason
        if self.scene is not None:
            doc["scene"] = self.scene
        if self.checkers:
            doc["stats"]["checkers"] = self.checkers
        if self.notes:
            doc["notes"] = list(self.notes)
        return doc
