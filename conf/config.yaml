# tampkit's settings, in one place. Override any key on the command line: key=value
# (e.g. `tampkit run resolution=0.02 seed=3 feasibility=motion`); `+experiment=NAME` runs an experiment.
defaults:
  - tampkit_schema          # the typed schema (tampkit/config.py): wrong keys and types are errors
  - strategy: idtmp         # strategy/*.yaml, or any strategy a plugin registers
  - feasibility: motion     # motion: plain IDTMP; nfc / dvh: a learned screen, the motion planner refines
  - domain: unpack          # domain/*.yaml, or any registered domain (`tampkit plugins`)
  - _self_

seed: 0                     # seeds the SMT solver, IK restarts and OMPL: same seed, same plan
resolution: 0.04            # metres between the grid locations a region is cut into
time_limit: 300.0           # seconds per solve
generalisation: relevant    # how a failed step is learned: plan | state | relevant (see strategy/idtmp.yaml)
max_horizon: 30             # the deepest horizon (number of actions) tried
quick: false                # experiments: a reduced run (smoke tests, CI)
verbose: false              # print every rejected plan while solving

# checkers.NAME.KEY: settings of each registered checker, filled with their defaults
# (e.g. checkers.motion.planner=RRTstar checkers.motion.planning_time=0.5).

hydra:
  job:
    chdir: false
