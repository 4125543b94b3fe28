"""Feasibility checkers: the motion-planning checker, the learned checkers and what makes them.

The checker protocol (query, result, typed failure) is in tampkit.core.feasibility and
tampkit.core.failure; tampkit.feasibility.protocol is kept as a name for it.
"""
