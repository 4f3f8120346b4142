"""The wrist's design: the paper's geometry, the URDF it generates, and the URDF checker."""
