"""Nonlinear dynamics of the capsule (Section 4, Figs. 6, 8, 10).

Stroboscopic (Poincaré) map on the bounded coordinates ``(X_r, V_r, V_c)``
(:mod:`.poincare`), period detection (:mod:`.periodicity`), motion signatures
and attractor matching (:mod:`.signature`), brute-force bifurcation diagrams
(:mod:`.bifurcation`), basins of attraction (:mod:`.basins`) and
multistability along sweeps (:mod:`.multistability`).
"""

from __future__ import annotations

from .basins import BasinResult, basins_of_attraction
from .periodicity import detect_period, period_of_result
from .poincare import StroboscopicSamples, bounded_coordinates, state_scales, stroboscopic_map
from .signature import MotionSignature, measure_signature, motion_signature, settle

__all__ = [
    "BasinResult",
    "MotionSignature",
    "StroboscopicSamples",
    "basins_of_attraction",
    "bounded_coordinates",
    "detect_period",
    "measure_signature",
    "motion_signature",
    "period_of_result",
    "settle",
    "state_scales",
    "stroboscopic_map",
]
