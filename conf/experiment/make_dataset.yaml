# @package _global_
# Generate a feasibility dataset: sampled scenes labelled by the motion checker in 5 grasp directions.
#   tampkit run +experiment=make_dataset dataset.size=20000 dataset.seed=1 dataset.path=data/ds1
#   tampkit run +experiment=make_dataset quick=true             (40 scenes, for smoke tests)
# The dataset settings (dataset.*: tampkit/config.py's DatasetConfig, pulled in below) and the motion
# checker's (checkers.motion.*); docs/datasets.md explains each, and how to run the generation as cluster jobs.
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)

experiment:
  name: make_dataset
  runner: make_dataset
