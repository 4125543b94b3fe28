"""The TAMP core: the problem as planned, the task-motion interface, the feasibility pipeline,
strategy contract, results and their verification."""
