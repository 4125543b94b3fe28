# @package _global_
# Evaluate a DVH checkpoint (checkers.dvh.checkpoint=PATH) on a dataset, like evaluate_nfc.
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)

experiment:
  name: evaluate_dvh
  runner: evaluate
  checker: dvh
