# @package _global_
# The paper's discretisation sweep on Unpack: plain IDTMP (feasibility=motion) at five steps, with
# the default relevant generalisation beside the authors' state generalisation.
#   tampkit run +experiment=unpack_sweep            (the full sweep)
#   tampkit run +experiment=unpack_sweep quick=true (a reduced one, for smoke tests)
defaults:
  - override /domain: unpack
  - override /feasibility: motion

time_limit: 300.0

experiment:
  name: unpack_sweep
  runner: sweep
  resolutions: [0.10, 0.08, 0.06, 0.04, 0.02]
  seeds: [0, 1, 2]
  variants:
    relevant: [generalisation=relevant]
    state: [generalisation=state]
  quick:
    resolutions: [0.10, 0.06]
    seeds: [0]
