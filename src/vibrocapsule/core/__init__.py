"""Compiled numerical kernels: SI floats and arrays in, status codes out, no I/O.

Nothing in this package imports pandas, xarray, matplotlib or dask, and no
kernel raises: failures come back as status codes (:mod:`.codes`).
"""
