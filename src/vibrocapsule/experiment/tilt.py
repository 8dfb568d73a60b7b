"""Friction coefficient from the tilt test of Section 3.2.

The surface is lifted slowly until the resting capsule starts to slide; at that
angle ``theta`` the weight's component along the slope equals the static
friction, ``M g sin(theta) = mu M g cos(theta)``, so ``mu = tan(theta)``.

An angle read on a scale of resolution ``delta`` is only known to lie within
``+/- delta/2`` (a rectangular distribution, standard uncertainty
``delta/sqrt(12)``). Repeated trials add the standard error of their mean. The
uncertainty is propagated to first order, ``u(mu) = u(theta) / cos(theta)^2``,
and the exact interval ``[tan(theta - delta/2), tan(theta + delta/2)]`` is
reported alongside (``tan`` is convex on ``(0, pi/2)``, so the interval is
skewed upwards).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True, slots=True)
class TiltFriction:
    """Result of :func:`friction_from_tilt`.

    Attributes
    ----------
    mu : float
        ``tan(theta)``. [-]
    stderr : float
        Standard uncertainty of ``mu`` (first-order propagation). [-]
    interval : tuple of float
        ``(tan(theta - delta/2), tan(theta + delta/2))``, the values compatible with
        the resolution alone (mean angle of the trials). [-]
    angle : float
        Mean slip angle. [rad]
    angle_stderr : float
        Its standard uncertainty: ``sqrt(delta^2/12 + s^2/n)``. [rad]
    trials : int
    """

    mu: float
    stderr: float
    interval: tuple[float, float]
    angle: float
    angle_stderr: float
    trials: int


def friction_from_tilt(angle, *, resolution: float, degrees: bool = True) -> TiltFriction:
    """``mu = tan(theta)`` from slip angle(s) read with a given resolution.

    Parameters
    ----------
    angle : float or array_like
        Slip angle of one trial, or of repeated trials (their mean is used).
    resolution : float
        Smallest division of the angle scale (same unit as ``angle``), >= 0.
    degrees : bool, default True
        Whether ``angle`` and ``resolution`` are in degrees (else radians).

    Returns
    -------
    TiltFriction

    Raises
    ------
    ParameterError
        If an angle is outside ``(0, 90)`` degrees or the resolution is negative.

    Examples
    --------
    >>> r = friction_from_tilt(17.3, resolution=0.5)
    >>> round(r.mu, 4), round(r.stderr, 4)
    (0.3115, 0.0028)
    """
    a = np.atleast_1d(np.asarray(angle, dtype=float)).reshape(-1)
    scale = math.pi / 180.0 if degrees else 1.0
    unit = "deg" if degrees else "rad"
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ParameterError(f"tilt angle(s) must be finite numbers; got {angle!r}")
    if not np.isfinite(resolution) or resolution < 0:
        raise ParameterError(f"`resolution` must be >= 0 {unit}; got {resolution!r}")
    theta = a * scale
    if np.any(theta <= 0) or np.any(theta >= math.pi / 2):
        raise ParameterError(f"tilt angle(s) must lie in (0, 90) deg; got {angle!r} {unit}")
    delta = float(resolution) * scale
    mean = float(theta.mean())
    var = delta * delta / 12.0
    if a.size > 1:
        var += float(theta.var(ddof=1)) / a.size
    u_theta = math.sqrt(var)
    mu = math.tan(mean)
    u_mu = u_theta / math.cos(mean) ** 2
    lo = math.tan(max(mean - delta / 2, 0.0))
    hi = math.tan(min(mean + delta / 2, math.pi / 2 * (1 - 1e-12)))
    return TiltFriction(mu=mu, stderr=u_mu, interval=(lo, hi), angle=mean,
                        angle_stderr=u_theta, trials=int(a.size))
