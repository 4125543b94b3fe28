"""The built-in checkers' settings and their defaults (checkers.NAME.KEY).

A module of plain values: the registry reads it to list and compose the settings without
importing the checkers themselves (numpy, OMPL, pybullet), which a solve imports when it uses them.
"""

from __future__ import annotations

from typing import Any

MOTION: dict[str, Any] = {
    "planner": "RRTConnect",        # any OMPL geometric planner by name
    "planning_checks": 25000,       # validity checks of path planning per query (all grasp candidates together)
    "planning_time": 5.0,           # outer wall-clock limit of path planning per query, seconds
    "ik_attempts": 8,               # IK tries per grasp candidate: the current configuration, then random
    "collision_tolerance": 1e-5,    # metres of penetration that still count as contact, not collision
    "check_resolution": 0.01,       # radians per joint between densely re-checked configurations
    "interpolation": 0.05,          # radians per joint between returned waypoints, at most 0.25; 0: planner vertices split at 0.25
    "simplify": True,               # shortcut planner paths (deterministic)
    "grasp_depth": 0.025,           # metres the fingertips reach past the grasped face
    "grasp_offset": 0.0,            # metres the whole hand stands off the face
    "approach_distance": 0.05,      # metres of straight approach to a grasp
    "retreat_distance": 0.05,       # metres the empty hand backs out before a pick's path
    "lift_distance": 0.05,          # metres a carried body is at least lifted before and lowered after its path
    "transfer_margin": 0.02,        # metres a carried body (and the fingertips) clears neighbouring bodies by
    "max_lift": 0.5,                # metres: the adaptive lift and descent never exceed this
    "cartesian_step": 0.01,         # metres between IK waypoints of straight-line segments
    "culprit_analysis": True,       # on a path failure, plan without the movable bodies to name blockers
}

LEARNED: dict[str, Any] = {
    "checkpoint": "",          # a .safetensors file; empty: the shipped one
    "beta": 0.5,               # feasible when the predicted probability exceeds beta
    "threads": 1,              # BLAS threads for the forward pass
    "abstain": True,           # queries outside the card's trained ranges go to the refiner unscreened
    "allow_degenerate": False,  # use a checkpoint whose card marks it degenerate
}
