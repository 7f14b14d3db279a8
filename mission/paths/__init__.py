"""Geometric paths for TFL path following; see ``mission.path`` for the public API."""
