"""Motion planning: grasps, inverse kinematics and the OMPL path planner."""
