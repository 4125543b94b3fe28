# @package _global_
# The screen's threshold beta from 0.1 to 0.9: held-out error rates, and solves on Unpack and random scenes.
# Per beta (checkers.nfc.beta): false feasible and false infeasible on held-out data, and plans refined,
# motion calls and total time on Unpack and on a few random Unpack scenes, plain IDTMP beside.
#   tampkit run +experiment=threshold_sweep
#   tampkit run +experiment=threshold_sweep dataset.path=data/test        (an existing held-out set)
#   tampkit run +experiment=threshold_sweep experiment.checker=dvh checkers.dvh.checkpoint=PATH
#   tampkit run +experiment=threshold_sweep quick=true                    (smoke tests)
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)
  - override /domain: unpack

time_limit: 300.0

dataset:
  size: 1000                # the held-out set, generated in the run folder when dataset.path is not given
  seed: 99                  # a seed the shipped NFC was not trained on

experiment:
  name: threshold_sweep
  runner: threshold_sweep
  checker: nfc              # nfc or dvh (checkers.NAME.checkpoint: which model)
  betas: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
  unpack_resolution: 0.02   # Unpack's grid step in the solves
  random_scenes: 5          # scenes 0 ... N-1 of random_unpack's generator ...
  scene_resolution: 0.04    # ... solved at this step
  scene_seed: 0
  generator: null           # random_unpack's experiment.generator ranges (null: its defaults)
  part: 0                   # a split run: this job takes the solves at positions % parts == part
  parts: 1
  quick:
    betas: [0.3, 0.7]
    random_scenes: 1
    unpack_resolution: 0.1
