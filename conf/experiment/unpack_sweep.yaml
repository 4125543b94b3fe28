# @package _global_
# The paper's discretisation sweep on Unpack (its Fig. 5): plain IDTMP (feasibility=motion) and IDTMP-NFC
# (feasibility=nfc: the shipped NFC screens, the motion planner refines) at five steps, each with the
# default relevant generalisation and with the authors' state generalisation.
#   tampkit run +experiment=unpack_sweep            (the full sweep)
#   tampkit run +experiment=unpack_sweep quick=true (a reduced one, for smoke tests)
#   tampkit run -m +experiment=unpack_sweep experiment.parts=2 experiment.part=0,1 \
#       hydra/launcher=joblib hydra.launcher.n_jobs=2 hydra.sweep.dir=runs/sweep && tampkit report runs/sweep
defaults:
  - override /domain: unpack

time_limit: 300.0

experiment:
  name: unpack_sweep
  runner: sweep
  resolutions: [0.10, 0.08, 0.06, 0.04, 0.02]
  seeds: [0, 1, 2]
  part: 0                 # a split run: this job takes the runs at positions % parts == part
  parts: 1
  variants:
    relevant: [feasibility=motion, generalisation=relevant]
    state: [feasibility=motion, generalisation=state]
    nfc_relevant: [feasibility=nfc, generalisation=relevant]
    nfc_state: [feasibility=nfc, generalisation=state]
  quick:
    resolutions: [0.10, 0.06]
    seeds: [0]
    variants: [relevant, state]
