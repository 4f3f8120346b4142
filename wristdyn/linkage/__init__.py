"""Joint space ↔ actuator space: the triangle linkages, the cylinders' own bodies, their compiled law."""
