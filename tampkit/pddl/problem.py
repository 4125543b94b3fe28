"""A PDDL problem as tampkit sees it: parsed, checked, extended by a scene, grounded, validated."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from tampkit.core.errors import InputError
from tampkit.pddl.grounding import GroundAction, GroundTask, ground
from tampkit.pddl.reader import parse_pddl, read_problem
from tampkit.pddl.support import check_supported


@dataclass
class PddlProblem:
    """A parsed and checked PDDL problem (unified-planning Problem inside)."""

    domain_file: str
    problem_file: str
    up: object
    notes: list[str] = field(default_factory=list)
    _object_index: dict | None = field(default=None, repr=False, compare=False)

    @property
    def domain_name(self) -> str:
        """The domain's name as written in the domain file."""
        name = getattr(self.up, "name", "") or ""
        return name

    def add_objects(self, names: Sequence[str], type_name: str, source: str) -> None:
        """Add objects of a user type (e.g. the locations a scene discretises)."""
        up = self.up
        try:
            utype = up.user_type(type_name)
        except Exception:
            raise InputError(f"the domain has no type {type_name!r}", source=source) from None
        from unified_planning.model import Object

        # unified-planning's add_object checks each name against every object (quadratic: 100 s
        # for 5,000 locations), so names are checked here against one set and appended in bulk.
        taken = {o.name for o in up.all_objects} | {f.name for f in up.fluents} | \
            {a.name for a in up.actions} | {t.name for t in up.user_types}
        new = []
        for n in names:
            if n in taken:
                raise InputError(f"object {n!r} is already declared by the problem", source=source)
            taken.add(n)
            new.append(Object(n, utype, up.environment))
        store = getattr(up, "_objects", None)
        if isinstance(store, list):          # unified-planning 1.3's ObjectsSetMixin storage
            store.extend(new)
        else:
            up.add_objects(new)
        self._object_index = None

    def add_facts(self, facts: Sequence[str], source: str) -> None:
        """Make facts written "(pred obj ...)" true in the initial state."""
        up = self.up
        env = up.environment
        if getattr(self, "_object_index", None) is None:
            self._object_index = {o.name: o for o in up.all_objects}
        objects = self._object_index
        for text in facts:
            parts = text.strip().strip("()").split()
            if not parts:
                raise InputError(f"empty fact {text!r}", source=source)
            pred, args = parts[0], parts[1:]
            if not up.has_fluent(pred):
                raise InputError(f"fact {text}: the domain has no predicate {pred!r}", source=source)
            fl = up.fluent(pred)
            if fl.arity != len(args):
                raise InputError(f"fact {text}: {pred} takes {fl.arity} arguments, got {len(args)}",
                                 source=source)
            objs = []
            for a in args:
                if a not in objects:
                    raise InputError(f"fact {text}: no object {a!r}", source=source)
                objs.append(env.expression_manager.ObjectExp(objects[a]))
            try:
                up.set_initial_value(env.expression_manager.FluentExp(fl, objs), True)
            except Exception as exc:       # unified-planning's type errors: wrong argument types
                raise InputError(f"fact {text}: {exc}", source=source) from None

    def ground(self) -> GroundTask:
        """Ground with reachability pruning."""
        task = ground(self.up, source=self.problem_file)
        task.notes.extend(self.notes)
        return task


def load_problem(domain_file: str | Path, problem_file: str | Path) -> PddlProblem:
    """Parse and check a domain and problem; faults are InputErrors naming file and line."""
    up = read_problem(domain_file, problem_file)
    try:
        notes = check_supported(up, source=str(problem_file))
    except InputError:
        # name the domain file when the domain alone already uses the feature
        check_supported(parse_pddl(domain_file), source=str(domain_file))
        raise
    return PddlProblem(str(domain_file), str(problem_file), up, notes)


def up_plan(task: GroundTask, actions: Sequence[GroundAction]):
    """The plan as a unified-planning SequentialPlan over the lifted actions."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    up = task.problem
    names = {o for a in actions for o in a.args}
    objects = {o.name: o for o in up.all_objects if o.name in names}
    return SequentialPlan([ActionInstance(up.action(a.name), [objects[o] for o in a.args])
                           for a in actions])


def validate_plan(task: GroundTask, actions: Sequence[GroundAction]) -> tuple[bool, str, float]:
    """Check a plan with unified-planning's sequential plan validator: (valid, reason, seconds)."""
    from tampkit.pddl.engines import sequential_validator

    t0 = time.perf_counter()
    up = task.problem
    validator = sequential_validator()
    from unified_planning.engines import ValidationResultStatus

    if validator.supports(up.kind):
        with validator as v:
            res = v.validate(up, up_plan(task, actions))
    else:   # a kind outside the sequential validator's: the engine factory chooses one
        from unified_planning.shortcuts import PlanValidator

        with PlanValidator(problem_kind=up.kind, plan_kind=up_plan(task, actions).kind) as v:
            res = v.validate(up, up_plan(task, actions))
    ok = res.status == ValidationResultStatus.VALID
    reason = "" if ok else str(getattr(res, "reason", "") or res.status.name) + \
        (f" ({res.inapplicable_action})" if getattr(res, "inapplicable_action", None) else "")
    return ok, reason, time.perf_counter() - t0
