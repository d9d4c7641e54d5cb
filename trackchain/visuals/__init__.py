"""Figures (matplotlib lives only here)."""
