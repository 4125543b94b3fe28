"""The geometric tolerances that decide contact, collision and "in the hand", in the order they must keep.

Three parts of tampkit measure interpenetration, each with its own query: the scene loader (exact
box-box penetration), the motion checker (Bullet's collision pass: contact manifolds) and the final
check of a plan (pairwise `getClosestPoints` in a fresh client). Two queries of one configuration
differ by a few micrometres, so equal tolerances let one part reject what another accepted: a start
state the loader passed that every motion query then finds in collision, or a plan the motion
checker made that the final check refuses. The order below makes each part at least as strict as
the one after it, so that what one accepts the next accepts too:

    START_DEPTH  <  CONTACT_TOLERANCE  <  REPLAY_TOLERANCE
    (loader)        (motion checker)      (final check of a plan)

The "in the hand" tolerances follow the same rule: inverse kinematics reaches its target more
closely (tampkit.motion.ik) than the final check asks of a hand at a body.
See docs/reliability.md#tolerances.
"""

from __future__ import annotations

# metres of penetration the motion checker counts as contact, not collision (the default of
# checkers.motion.collision_tolerance): a box on its support, a fingertip touching a box
CONTACT_TOLERANCE = 1e-5
# metres: deeper interpenetration of two bodies at the start is a scene error. Half the checker's
# tolerance, so that no start state the loader accepts is in collision for the motion checker.
START_DEPTH = CONTACT_TOLERANCE / 2
# metres: the final check of a plan counts deeper penetration as a collision. Twice the checker's
# tolerance: the margin covers what separates the two queries, never a real collision (20 um).
REPLAY_TOLERANCE = 2 * CONTACT_TOLERANCE

# a held body sits this close to its grasp (end-effector pose x grasp); a grasp is of a known kind
# within these; a released body stands this close to the place's target pose
HOLD_POSITION = 1e-3         # metres
HOLD_ANGLE = 1e-2            # radians

# radians: the most any joint may move between two consecutive waypoints of a trajectory. The
# motion checker's waypoints are 0.05 rad apart (checkers.motion.interpolation, at most this
# bound) and its straight tool lines refuse IK jumps above it; a bigger step is a jump that no
# dense check between waypoints makes safe (a real controller would not follow that straight line).
MAX_WAYPOINT_STEP = 0.25


def length(metres: float) -> str:
    """A length for a message, 3 significant digits in a unit that shows them: '11.2 um', '3.4 mm', '465 mm'.

    ASCII "um" for micrometres: a message must print on any terminal's encoding.
    """
    a = abs(metres)
    if a < 1e-3:
        return f"{metres * 1e6:.3g} um"
    if a < 1.0:
        return f"{metres * 1e3:.3g} mm"
    return f"{metres:.3g} m"
