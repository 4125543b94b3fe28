# @package _global_
# Train the DVH baseline (the desktop image, 160 x 120 over 0.8 x 0.6 m) on a feasibility dataset.
#   tampkit run +experiment=train_dvh dataset.path=data/train
#   tampkit run +experiment=train_dvh dataset.path=data/train train.model.name=dvh_wide   (320 x 240 over 1.6 x 1.2 m)
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)
  - /schema/train@train       # the train.* settings (docs/configuration.md)

train:
  model:
    name: dvh
experiment:
  name: train_dvh
  runner: train
