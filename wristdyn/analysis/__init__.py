"""Analyses on the model: modal analysis, natural frequencies and linear models (:func:`linearize`)."""
