"""Analyses on the model: modal analysis and natural frequencies."""
