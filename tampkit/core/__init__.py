"""The bottom of tampkit: errors, limits, and the value types every other package exchanges.

Poses and boxes (`pose`, `geometry`), the geometric state along a plan (`state`), the feasibility
query, result and failure types with the checker protocol (`feasibility`, `failure`), and the plan
types (`plan`). Nothing here imports a physics engine, a solver, torch or a config library
(tests/test_layering.py checks it), so any part of tampkit, and any plugin, may import it.
"""
