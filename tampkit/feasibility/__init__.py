"""Feasibility checkers: the protocol, the motion-planning checker and (later) learned checkers."""
