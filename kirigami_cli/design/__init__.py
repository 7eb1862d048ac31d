"""Inverse design: the target, the mappings, refinement, verification, fabrication checks."""
