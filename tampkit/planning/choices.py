"""The task planners' named choices, light enough for the settings modules (no z3, no unified-planning)."""

from __future__ import annotations

ENCODINGS = ("auto", "factored", "ground")          # how a plan step becomes a formula (tampkit.planning.smt)
OPTIMALITY = ("auto", "prove", "bounded")           # how the SMT planner deepens (tampkit.planning.smt)
PLANNERS = ("fast-downward", "fast-downward-opt", "pyperplan")   # classical planners (tampkit.planning.classical)
