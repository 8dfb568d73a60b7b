"""Period detection on stroboscopic samples.

A motion is *period-k* when its stroboscopic samples repeat every ``k``
excitation periods (Fig. 10: period-1 and period-2 motions). On the bounded
coordinates ``(X_r, V_r, V_c)`` of :mod:`~vibrocapsule.analysis.poincare` the
test is

    max_i |y_i(n) - y_i(n - k)| / s_i <= tol

for every ``n`` in the last ``repeats * k`` samples (at least
``min_checks``), where ``s`` are the scales of
:func:`~vibrocapsule.analysis.poincare.state_scales`. The smallest such ``k``
up to ``max_period`` is the period; ``0`` means "not periodic within the
horizon" (quasi-periodic, chaotic, a long transient, or a period above
``max_period``).

Examples
--------
>>> import numpy as np
>>> from vibrocapsule.analysis.periodicity import detect_period
>>> y = np.tile([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]], (20, 1))
>>> detect_period(y, scales=np.ones(3))
2
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError

#: Default normalised tolerance of the period test (see docs/design.md).
DEFAULT_TOLERANCE = 1e-6
#: Largest period searched by default.
DEFAULT_MAX_PERIOD = 16
#: Number of repetitions of the cycle that must agree.
DEFAULT_REPEATS = 3
#: Minimum number of sample pairs compared for any k.
DEFAULT_MIN_CHECKS = 4


def required_samples(max_period: int = DEFAULT_MAX_PERIOD, repeats: int = DEFAULT_REPEATS,
                     min_checks: int = DEFAULT_MIN_CHECKS) -> int:
    """Number of trailing samples :func:`detect_period` needs to test every ``k <= max_period``."""
    return max_period + max(repeats * max_period, min_checks) + 1


def cycle_mismatch(points, k: int, *, scales=None, repeats: int = DEFAULT_REPEATS,
                   min_checks: int = DEFAULT_MIN_CHECKS) -> float:
    """Largest normalised difference ``|y(n) - y(n - k)| / s`` over the tail.

    Returns ``inf`` when there are too few samples to make the comparison.
    """
    y = np.asarray(points, dtype=float)
    s = np.ones(y.shape[-1]) if scales is None else np.asarray(scales, dtype=float)
    m = max(repeats * k, min_checks)
    if y.shape[0] < m + k:
        return float("inf")
    tail = y[-(m + k):]
    d = np.abs(tail[k:] - tail[:-k]) / s
    if not np.all(np.isfinite(d)):
        return float("inf")
    return float(np.max(d))


def detect_period(
    points,
    *,
    scales=None,
    tol: float = DEFAULT_TOLERANCE,
    max_period: int = DEFAULT_MAX_PERIOD,
    repeats: int = DEFAULT_REPEATS,
    min_checks: int = DEFAULT_MIN_CHECKS,
) -> int:
    """Smallest ``k`` for which the trailing samples repeat every ``k`` periods.

    Parameters
    ----------
    points : array_like, shape (n, d)
        Stroboscopic samples, oldest first (e.g. ``(X_r, V_r, V_c)``).
    scales : array_like, shape (d,), optional
        Normalising sizes of each coordinate (default 1).
    tol : float, default 1e-6
        Normalised tolerance.
    max_period : int, default 16
        Largest period tested.
    repeats, min_checks : int
        The last ``max(repeats * k, min_checks)`` samples must each match the
        sample ``k`` periods earlier.

    Returns
    -------
    int
        The period ``k >= 1``, or ``0`` if the samples are not periodic within
        the horizon (or contain non-finite values).
    """
    if not tol > 0:
        raise ParameterError(f"`tol` must be > 0; got {tol!r}")
    if int(max_period) < 1:
        raise ParameterError(f"`max_period` must be >= 1; got {max_period!r}")
    y = np.asarray(points, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    for k in range(1, int(max_period) + 1):
        if cycle_mismatch(y, k, scales=scales, repeats=repeats, min_checks=min_checks) <= tol:
            return k
    return 0


def period_of_result(result, *, tol: float = DEFAULT_TOLERANCE,
                     max_period: int = DEFAULT_MAX_PERIOD) -> int:
    """Period of a :class:`~vibrocapsule.SimulationResult` from its ``strobe``.

    The test runs on the bounded coordinates ``(X_r, V_r, V_c)`` at the end of
    the run (transient included in the samples available); 0 when the run
    failed or the motion is not periodic within the horizon.

    Examples
    --------
    >>> from vibrocapsule import PWMExcitation, get_preset, simulate
    >>> r = simulate(get_preset("case1"), PWMExcitation(0.05, 9.0, 0.5))
    >>> period_of_result(r)
    1
    """
    from .poincare import bounded_coordinates, state_scales

    if not result.success:
        return 0
    scales = state_scales(result.params, result.excitation)
    return detect_period(bounded_coordinates(result.strobe), scales=scales, tol=tol,
                         max_period=max_period)
