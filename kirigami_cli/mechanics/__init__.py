"""Mechanics of the stretched sheet: elastica ribbons, boundary models, the forward model."""
