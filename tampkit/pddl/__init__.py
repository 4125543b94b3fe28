"""The PDDL front end: parse with unified-planning, check features, ground, validate plans."""
