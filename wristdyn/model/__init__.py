"""The mechanical model: the Wrist (Pinocchio), its compiled rigid-body kernels, the closed chain, the paper's model."""
