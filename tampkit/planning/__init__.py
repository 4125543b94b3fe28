"""Task planning: the incremental SMT planner that IDTMP drives."""
