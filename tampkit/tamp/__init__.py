"""The TAMP core: the problem as planned, the task-motion interface, the feasibility pipeline,
the strategy contract and one solve (the plan types are in tampkit.core.plan)."""
