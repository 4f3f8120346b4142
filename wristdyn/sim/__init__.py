"""Simulation: the state schema, the plant, the drivers (compiled loop, Python controller), health, results."""
