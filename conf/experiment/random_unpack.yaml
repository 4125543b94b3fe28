# @package _global_
# IDTMP and IDTMP-NFC on random Unpack scenes, the regions on tables at random places (the paper's Fig. 6).
# The start and goal tables stand at random bearings, distances and heights around the robot
# (tampkit/experiments/random_scenes.py; docs/experiments.md).
#   tampkit run +experiment=random_unpack                              (100 scenes at 0.04 m)
#   tampkit run +experiment=random_unpack experiment.dvh_checkpoint=PATH   (adds the DVH variants)
#   tampkit run +experiment=random_unpack quick=true                   (2 scenes, for smoke tests)
#   tampkit run -m +experiment=random_unpack experiment.parts=2 experiment.part=0,1 \
#       hydra/launcher=joblib hydra.launcher.n_jobs=2 hydra.sweep.dir=runs/ru && tampkit report runs/ru
defaults:
  - override /domain: unpack

resolution: 0.04
time_limit: 120.0           # per solve of a kept scene

experiment:
  name: random_unpack
  runner: random_unpack
  scenes: 100               # scenes 0 ... scenes-1 of scene_seed
  scene_seed: 0             # same seed, same scenes (independent of `seed`, which seeds the solves)
  keep:                     # a scene is kept when this variant solves it within time_limit seconds
    variant: relevant
    time_limit: 60.0
  dvh_checkpoint: null      # a DVH checkpoint: adds dvh_relevant and dvh_state
  part: 0                   # a split run: this job takes scenes with index % parts == part
  parts: 1
  generator:                # [low, high] ranges, sampled uniformly (docs/experiments.md)
    distance: [0.42, 0.72]        # m: a table top's centre from the robot's base, horizontally
    bearing: [-135.0, 135.0]      # degrees from the robot's front (+x)
    height: [0.45, 0.8]           # m: a table top above the floor (the robot's base is at 0.6)
    start_table: [0.3, 0.3]       # m: the start table's top (holds region1, 0.2 x 0.2)
    goal_table: [0.4, 0.4]        # m: the goal table's top (holds region2, 0.3 x 0.3)
    clearance: 0.05               # m: between the tables, and from the robot's mount
    max_tries: 200                # placement tries per table
  variants:
    relevant: [feasibility=motion, generalisation=relevant]
    state: [feasibility=motion, generalisation=state]
    nfc_relevant: [feasibility=nfc, generalisation=relevant]
    nfc_state: [feasibility=nfc, generalisation=state]
  quick:
    scenes: 2
    variants: [relevant, nfc_relevant]
