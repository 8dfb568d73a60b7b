"""Readers and writers at the edge of the package: one module per format."""
