"""Plane geometry: curves, the flat precursor, the cut layout."""
