# tampkit's settings, in one place. Override any key on the command line: key=value
# (e.g. `tampkit run resolution=0.02 seed=3 feasibility=motion`); `+experiment=NAME` runs an experiment.
defaults:
  - tampkit_schema          # the typed schema (tampkit/config.py): wrong keys and types are errors
  - strategy: idtmp         # strategy/*.yaml, or any strategy a plugin registers
  - feasibility: motion     # motion: plain IDTMP; nfc / dvh: a learned screen, the motion planner refines
  - domain: unpack          # domain/*.yaml, or any registered domain (`tampkit plugins`); domain=PATH: a pack folder
  - locations: scene        # placement generator: the scene's choice (grid if none), or locations=grid|sampled|...
  - _self_

seed: 0                     # seeds the SMT solver, IK restarts and OMPL: same seed, same plan
resolution: 0.04            # metres between the grid locations a region is cut into
time_limit: 300.0           # wall-clock seconds per solve, every phase included (`tampkit solve`: from its start)
max_locations: 100000       # refuse a discretisation with more locations (counted before they are made)
max_ground_actions: 1000000 # stop grounding past this many ground actions (about 1 kB of memory each)
generalisation: relevant    # how a failed step is learned: plan | state | relevant (see strategy/idtmp.yaml)
max_horizon: 100            # the deepest horizon (number of actions) tried
quick: false                # experiments: a reduced run (smoke tests, CI)
verbose: false              # print every rejected plan while solving

# checkers.NAME.KEY: settings of each registered checker, filled with their defaults
# (e.g. checkers.motion.planner=RRTstar checkers.motion.planning_time=0.5).
# locations.NAME.KEY: settings of each placement generator (e.g. locations=sampled locations.sampled.count=20);
# null: the scene's value, else the generator's default.

# Feasibility datasets (the training data of learned checkers; docs/datasets.md):
#   tampkit run +experiment=make_dataset dataset.size=20000 dataset.seed=1 dataset.path=data/ds1
dataset:
  path: null                # the dataset folder (default: dataset/ in the run directory)
  size: 1000                # scenes; each is labelled in the 5 grasp directions
  seed: 0                   # same seed, same scenes, same labels, byte-identical shards
  shard_size: 250           # scenes per shard file (the unit of parallel work and of resuming)
  workers: 0                # local processes (0: one per core)
  part: 0                   # cluster jobs: this job makes the shards with index % parts == part
  parts: 1
  robot:                    # the robot set-up every scene shares (a checker is trained for one)
    urdf: iiwa_gripper
    base_position: [0.0, 0.0, 0.6]
    mount_size: [0.2, 0.2, 0.6]     # a static box under the base, standing on the floor; [] for none
  sampler:                  # [low, high] ranges, sampled uniformly; metres; positions relative to the base
    target_xy: [-0.85, 0.85]        # the target's x and y: the robot's whole workspace and beyond
    support_height: [-0.45, 0.4]    # the table top's height
    support_size: [0.5, 1.2]        # each side of the table top
    target_size: [0.03, 0.055]      # each side of the target's footprint (the fingers open 6 cm)
    target_height: [0.05, 0.2]
    neighbour_weights: [0.12, 0.12, 0.12, 0.11, 0.11, 0.1, 0.1, 0.1, 0.12]   # relative frequency of 0 ... 8 neighbours
    neighbour_size: [0.01, 0.15]    # each side of a neighbour's footprint (1 cm: walls)
    neighbour_height: [0.03, 0.3]
    close_fraction: 0.6             # share of neighbours placed close to the target ...
    close_gap: [0.002, 0.03]        # ... with this gap between the footprints; the others with far_gap
    far_gap: [0.03, 0.2]
    block_fraction: 0.3             # share of scenes whose neighbours fill cells of a 3 x 3 block around the target
    overlap_fraction: 0.03          # share of (scattered) neighbours that overlap the target's footprint
    shelf_fraction: 0.15            # share of scenes whose support is a board (a shelf) ...
    shelf_size: [0.2, 0.6]          # ... this wide, each side (also the overhead boards')
    shelf_thickness: [0.01, 0.04]
    shelf_drop: [0.1, 0.4]          # ... over a table this far below the board's bottom
    stack_fraction: 0.12            # share of scenes whose target stands on a box ...
    stack_height: [0.03, 0.15]      # ... this tall
    overhead_fraction: 0.12         # share of scenes with a board above the target ...
    overhead_gap: [0.01, 0.2]       # ... this far above the target's top
    window: 0.5                     # neighbours lie inside this target-centred square (the NFC image)
    desk_window: [0.8, 0.6]         # the target lies inside this table-centred window (the small DVH image)
    mount_clearance: 0.02           # the table keeps this far from the robot's mount
    max_tries: 50                   # placement tries per body before it is left out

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
