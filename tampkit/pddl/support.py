"""Which PDDL features tampkit's planner handles, and a clear error for those it does not.

The grounder and the SMT encoding handle typed STRIPS with negative, disjunctive, existential and
universal conditions, equality, constants, conditional and universal (forall) effects natively, so
no unified-planning compiler is needed to remove them (compiling conditional effects away can blow a
problem up exponentially; encoding them directly in SMT does not). Action costs are accepted and
ignored: plans are shortest in the number of actions.
"""

from __future__ import annotations

from tampkit.core.errors import UnsupportedFeature

SUPPORTED = frozenset({
    "ACTION_BASED", "FLAT_TYPING", "HIERARCHICAL_TYPING",
    "NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS", "EQUALITIES",
    "EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS",
    "CONDITIONAL_EFFECTS", "FORALL_EFFECTS", "PLAN_LENGTH",
})

IGNORED = {
    "ACTIONS_COST": "action costs are ignored: plans are shortest in the number of actions",
    "INT_NUMBERS_IN_ACTIONS_COST": None,
    "REAL_NUMBERS_IN_ACTIONS_COST": None,
    "STATIC_FLUENTS_IN_ACTIONS_COST": None,
    "FLUENTS_IN_ACTIONS_COST": None,
}

_NAMES = {
    "CONTINUOUS_TIME": "durative actions (:durative-actions)",
    "DISCRETE_TIME": "durative actions (:durative-actions)",
    "TIMED_EFFECTS": "timed initial literals (:timed-initial-literals)",
    "TIMED_GOALS": "timed goals",
    "INT_FLUENTS": "numeric fluents (:numeric-fluents / :fluents)",
    "REAL_FLUENTS": "numeric fluents (:numeric-fluents / :fluents)",
    "NUMERIC_FLUENTS": "numeric fluents (:numeric-fluents / :fluents)",
    "OBJECT_FLUENTS": "object fluents (:object-fluents)",
    "INCREASE_EFFECTS": "numeric effects (increase)",
    "DECREASE_EFFECTS": "numeric effects (decrease)",
    "FLUENTS_IN_BOOLEAN_ASSIGNMENTS": "assignments of one fluent's value to another",
    "STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS": "assignments of one fluent's value to another",
    "TRAJECTORY_CONSTRAINTS": "trajectory constraints (:constraints)",
    "STATE_INVARIANTS": "state invariants",
    "HIERARCHICAL": "hierarchical (HTN) problems",
    "FINAL_VALUE": "a metric other than plan length or action costs",
    "MAKESPAN": "a makespan metric",
    "OVERSUBSCRIPTION": "oversubscription goals",
    "SIMPLE_NUMERIC_PLANNING": "numeric planning",
    "GENERAL_NUMERIC_PLANNING": "numeric planning",
    "UNDEFINED_INITIAL_SYMBOLIC": "fluents without an initial value",
    "UNDEFINED_INITIAL_NUMERIC": "numeric fluents without an initial value",
}


def check_supported(problem, source: str | None = None) -> list[str]:
    """Raise UnsupportedFeature naming every unsupported feature; return notes on ignored ones."""
    features = set(problem.kind.features)
    notes: list[str] = []
    bad: list[str] = []
    for f in sorted(features):
        if f in SUPPORTED:
            continue
        if f in IGNORED:
            if IGNORED[f]:
                notes.append(IGNORED[f])
            continue
        bad.append(_NAMES.get(f, f.lower().replace("_", " ")))
    if bad:
        uniq = sorted(set(bad))
        raise UnsupportedFeature(
            "unsupported PDDL feature" + ("s" if len(uniq) > 1 else "") + ": " + "; ".join(uniq)
            + f" ({WHAT_IS_SUPPORTED})", source=source)
    return notes


WHAT_IS_SUPPORTED = ("tampkit plans with typed STRIPS plus negative, disjunctive and quantified conditions, "
                     "equality, constants, conditional and forall effects")
# features unified-planning's reader cannot read at all (it reports a syntax error at some later
# parenthesis): found in the text first, by tampkit.pddl.declarations, and named
UNREADABLE = {
    ":derived": "derived predicates (:derived)",
    ":derived-predicates": "derived predicates (:derived-predicates)",
    "preference": "preferences (preference ...)",
}
