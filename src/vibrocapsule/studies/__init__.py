"""Parameter studies (Section 4): sweeps, optimisation, and the paper's figures.

:mod:`~vibrocapsule.studies.executor` is the parallel, resumable layer shared
with the nonlinear-dynamics analyses.
"""

from __future__ import annotations

from .executor import run_tasks

__all__ = ["run_tasks"]
