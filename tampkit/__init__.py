"""tampkit: integrated task and motion planning with an incremental SMT task planner (IDTMP)
and pluggable feasibility checkers (motion planner, learned classifiers, your own)."""

__version__ = "0.1.0"
