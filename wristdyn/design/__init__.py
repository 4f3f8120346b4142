"""The wrist's design: parameters, part sizes and cylinders; its checks; the URDF, its checker; the paper's geometry."""
