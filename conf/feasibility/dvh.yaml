# The DVH baseline as a screen before the motion planner; needs a trained checkpoint:
#   tampkit run +experiment=train_dvh dataset.path=DATA   then   feasibility=dvh checkers.dvh.checkpoint=PATH
name: dvh
pipeline: [dvh, motion]
