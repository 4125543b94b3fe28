"""The geometric world: scene files, pybullet worlds, robots, replay and rendering."""
