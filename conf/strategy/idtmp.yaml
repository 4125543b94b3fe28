# IDTMP: incremental SMT task planning, a feasibility pipeline, failures learned as constraints.
name: idtmp
generalisation: ${generalisation}   # plan: block the failed prefix; state: forbid the action in that
                                    # exact symbolic state (the authors' code); relevant: forbid it while
                                    # the target and the culprit bodies are where they were (default)
max_horizon: ${max_horizon}
clear_at_last_horizon: true         # completeness: at the last horizon, retry what was rejected
reuse_prefixes: true                # a refined plan prefix is not motion-planned again
encoding: auto                      # auto | factored | ground: how a plan step becomes a formula.
                                    # factored: lifted action choice and finite-domain state, one step
                                    # independent of the number of locations; ground: one implication per
                                    # ground action; auto: factored above 500 ground actions where it applies
optimality: auto                    # prove: deepen one horizon at a time, the first plan is shortest;
                                    # bounded: plans of at most H actions, H from a classical planner;
                                    # auto: prove while each horizon's proof stays within proof_budget
proof_budget: 10000000              # z3 resource units per horizon proof (1-3 s here; counted, so
                                    # the same seed gives the same plan on a loaded machine)
tighten_budget: 10000000            # z3 resource units per attempt to shorten a bounded plan
upper_bound_planner: fast-downward  # fast-downward (LAMA, first plan) | fast-downward-opt | pyperplan
recheck_screened: false             # true: before a longer plan is tried, re-admit what the screens
                                    # rejected at this horizon (shortest plans, more motion calls)
screen_audits: 2                    # before the search deepens past a horizon that the screens' verdicts
                                    # made unsatisfiable, the refiner re-checks up to this many of their
                                    # uncertain rejections there (screen_audit_floor; likeliest first);
                                    # one found feasible re-admits them all at that horizon. 0: trust the
                                    # screens until the last horizon
screen_audit_floor: 0.5             # under state and plan generalisation, a horizon's screen rejection is
                                    # audited only when uncertain: the screens' p(feasible) that all the
                                    # plan's rejected steps are feasible (their product) at least this x the
                                    # screen's threshold beta; every one while a screen is suspect
                                    # (screen_suspect) or once an audit found a screen wrong on the problem.
                                    # Under relevant, any (an audit teaches the refiner's lesson by cause,
                                    # wider than the screen's). 0: audit any (the policy before)
screen_suspect: 0.9                 # a screen that has rejected more than this share of the queries it
                                    # answered on the problem is suspect: its confident rejections are audited
screen_distrust: 3                  # switch the screens off once this many audited rejections were found
                                    # feasible and they are at least as many as the confirmed ones (0: never)
screen_siblings: true               # a screen's rejection also learns the sibling queries it rejects in the
                                    # same batch: the body picked in its other directions, placed at its other
                                    # locations, from the same state
