# @package _global_
# Evaluate an NFC checkpoint (default: the shipped one; checkers.nfc.checkpoint=PATH for another) on a
# dataset at threshold checkers.nfc.beta and swept; writes metrics.json, evaluation.png and summary.md.
#   tampkit run +experiment=evaluate_nfc dataset.path=data/test
#   tampkit run +experiment=evaluate_nfc dataset.path=data/test dataset.size=5000 dataset.seed=99  (generated first if absent)
defaults:
  - /schema/dataset@dataset   # the dataset.* settings (docs/configuration.md)

experiment:
  name: evaluate_nfc
  runner: evaluate
  checker: nfc
  record_in_card: false     # true: write these metrics into the checkpoint's model card (held-out metrics)
