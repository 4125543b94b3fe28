# tampkit's settings, in one place. Override any key on the command line: key=value
# (e.g. `tampkit run resolution=0.02 seed=3 feasibility=motion`); `+experiment=NAME` runs an experiment.
defaults:
  - tampkit_schema          # the typed schema (tampkit/config.py): wrong keys and types are errors
  - strategy: idtmp         # idtmp | replan, or any strategy a plugin registers (its settings dataclass)
  - feasibility: motion     # motion: plain IDTMP; nfc / dvh: a learned screen, the motion planner refines
  - domain: unpack          # domain/*.yaml, or any registered domain (`tampkit plugins`); domain=PATH: a pack folder
  - locations: scene        # placement generator: the scene's choice (grid if none), or locations=grid|sampled|...
  - _self_

seed: 0                     # seeds the SMT solver, IK restarts and OMPL: same seed, same plan
resolution: 0.04            # metres between the grid locations a region is cut into
time_limit: 300.0           # wall-clock seconds per solve, every phase included (`tampkit solve`: from its start)
max_locations: 100000       # refuse a discretisation with more locations (counted before they are made)
max_ground_actions: 1000000 # stop grounding past this many ground actions (about 1 kB of memory each)
generalisation: null        # shortcut for strategy.generalisation: plan | state | relevant (null: the strategy's)
max_horizon: null           # shortcut for strategy.max_horizon, the deepest horizon tried (null: the strategy's)
quick: false                # experiments: a reduced run (smoke tests, CI)
verbose: false              # print every rejected plan while solving, and each audit of a screen

# checkers.NAME.KEY: settings of each registered checker, filled with their defaults
# (e.g. checkers.motion.planner=RRTstar checkers.motion.planning_time=0.5).
# locations.NAME.KEY: settings of each placement generator (e.g. locations=sampled locations.sampled.count=20);
# null: the scene's value, else the generator's default.

# Experiment-only settings (dataset.*, train.*) come with the experiments that read them
# (conf/experiment/*.yaml pull in their schema), e.g.
#   tampkit run +experiment=make_dataset dataset.size=20000 dataset.seed=1 dataset.path=data/ds1

hydra:
  job:
    chdir: false
  # Each run gets a folder of its own, also when several start in the same second (the process id).
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${tampkit.pid:}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}-${tampkit.pid:}
  callbacks:
    exit_status:              # a multirun's exit status is the worst of its jobs, wherever they ran
      _target_: tampkit.hydra_run.ExitStatusCallback
