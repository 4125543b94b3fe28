# replan: a classical planner (Fast Downward through unified-planning) re-plans after every failure,
# with each learned constraint compiled into the problem as an extra precondition.
name: replan
generalisation: ${generalisation}   # state | relevant (a blocked prefix cannot be compiled into PDDL)
max_horizon: ${max_horizon}
clear_at_last_horizon: true
reuse_prefixes: true
planner: fast-downward              # fast-downward (LAMA, first plan) | fast-downward-opt (optimal) | pyperplan
