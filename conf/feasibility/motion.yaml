# Plain IDTMP: the motion planner (IK + OMPL) is the only feasibility checker.
name: motion
pipeline: [motion]
