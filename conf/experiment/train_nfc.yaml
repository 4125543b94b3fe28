# @package _global_
# Train the NFC (the paper's classifier) on a feasibility dataset; writes nfc.safetensors, its model card
# nfc.md, training.png, history.csv, metrics.json and summary.md into the run directory.
#   tampkit run +experiment=train_nfc dataset.path=data/train          (generated first if absent)
#   tampkit run +experiment=train_nfc quick=true                       (40 scenes, 2 epochs: a smoke test)
# These are the settings of the shipped NFC (tampkit/feasibility/checkpoints/nfc.md). The paper's own:
#   train.pos_weight=balance 'train.model.hidden=[50,50,50,50]' train.augment=none
# docs/learned.md explains every train.* and train.model.* setting and what each choice measured.
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)
  - /schema/train@train       # the train.* settings (docs/configuration.md)

train:
  pos_weight: 1.5           # the paper weighs feasible labels by negatives/positives (~14 on our data): at
                            # beta 0.5 that gave 5.8 % false feasible; 1.5 balances the two error kinds
  augment: symmetry         # the robot set-up's 8 symmetries (turns about the base axis, mirror)
  epochs: 80
  patience: 6
  model:
    name: nfc
    hidden: [128, 128, 128, 128]   # the paper's 50-wide layers underfit (train loss = validation loss)
experiment:
  name: train_nfc
  runner: train
