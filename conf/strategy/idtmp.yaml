# IDTMP: incremental SMT task planning, a feasibility pipeline, failures learned as constraints.
name: idtmp
generalisation: ${generalisation}   # plan: block the failed prefix; state: forbid the action in that
                                    # exact symbolic state (the authors' code); relevant: forbid it while
                                    # the target and the culprit bodies are where they were (default)
max_horizon: ${max_horizon}
clear_at_last_horizon: true         # completeness: at the last horizon, retry what was rejected
reuse_prefixes: true                # a refined plan prefix is not motion-planned again
