# @package _global_
# The paper's discretisation sweep on Unpack (its Fig. 5): plain IDTMP (feasibility=motion) and IDTMP-NFC
# (feasibility=nfc: the shipped NFC screens, the motion planner refines) at five steps, each with the
# default relevant generalisation and with the authors' state generalisation.
#   tampkit run +experiment=unpack_sweep            (the full sweep)
#   tampkit run +experiment=unpack_sweep quick=true (a reduced one, for smoke tests)
defaults:
  - override /domain: unpack

time_limit: 300.0

experiment:
  name: unpack_sweep
  runner: sweep
  resolutions: [0.10, 0.08, 0.06, 0.04, 0.02]
  seeds: [0, 1, 2]
  variants:
    relevant: [feasibility=motion, generalisation=relevant]
    state: [feasibility=motion, generalisation=state]
    nfc_relevant: [feasibility=nfc, generalisation=relevant]
    nfc_state: [feasibility=nfc, generalisation=state]
  quick:
    resolutions: [0.10, 0.06]
    seeds: [0]
    variants: [relevant, state]
