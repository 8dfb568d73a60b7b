"""Figures. matplotlib is imported inside the functions, never at package import."""
