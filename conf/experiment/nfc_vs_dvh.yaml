# @package _global_
# The paper's Table I: the NFC and both DVH sizes trained and evaluated on the same datasets.
# The DVH's desktop images: 0.8 x 0.6 m at 160 x 120 and 1.6 x 1.2 m at 320 x 240. Writes
# results.csv (a row per model), summary.md (tampkit's figures beside the paper's), nfc_vs_dvh.png and
# models/NAME.safetensors with their cards. docs/learned.md explains it.
#   tampkit run +experiment=nfc_vs_dvh                       (datasets made in the run folder first)
#   tampkit run +experiment=nfc_vs_dvh dataset.path=data/train experiment.held_out.path=data/test
#   tampkit run +experiment=nfc_vs_dvh quick=true            (40 + 20 scenes, 1 epoch: a smoke test)
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)
  - /schema/train@train       # the train.* settings (docs/configuration.md)

dataset:
  size: 2000                # the training set (dataset.path: where; generated there when absent)
  seed: 21
train:                      # every model gets these: the paper's networks and loss weights, with symmetry
  pos_weight: balance       # augmentation (docs/learned.md); the shipped NFC's recipe (train_nfc.yaml) is
  augment: symmetry         # pos_weight=1.5 'train.model.hidden=[128,128,128,128]'
  epochs: 20
  patience: 5
  model:
    hidden: [50, 50, 50, 50]
experiment:
  name: nfc_vs_dvh
  runner: nfc_vs_dvh
  models: [nfc, dvh, dvh_wide]
  held_out:                 # the held-out set: the training set's sampler with its own seed
    path: null              # default: held_out/ in the run folder (generated when absent)
    size: 600
    seed: 22
  shipped: true             # also a row for the NFC that ships with tampkit, on the same held-out set
  query:                    # query-time measurement (numpy forward pass, one thread, CPU seconds)
    batch: 256              # actions per forward pass for the batched figure
    repeats: 7              # the median of this many measurements
    singles: 32             # actions asked one at a time per single-query measurement
  quick:                    # what quick=true keeps
    size: 40
    held_out_size: 20
    epochs: 1
