# @package _global_
# Train the NFC (the paper's classifier) on a feasibility dataset; writes nfc.safetensors, its model card
# nfc.md, training.png, history.csv, metrics.json and summary.md into the run directory.
#   tampkit run +experiment=train_nfc dataset.path=data/train          (generated first if absent)
#   tampkit run +experiment=train_nfc quick=true                       (40 scenes, 2 epochs: a smoke test)
# Settings: train.* (epochs, patience, batch_size, lr, split, pos_weight, seed, threads, output) and
# train.model.* (filters, kernels, strides, padding, pool, hidden); docs/learned.md explains each.
train:
  model:
    name: nfc
experiment:
  name: train_nfc
  runner: train
