"""The stroboscopic (Poincaré) map of the capsule at ``t = N T``.

The PWM force of Eq. (5) is ``T``-periodic and every run starts at an
on-edge, so the map ``P: s(N T) -> s((N + 1) T)`` is autonomous. The equations
of motion (8) depend on the capsule position ``X_c`` only through
``X_r = X_m - X_c`` (Eq. 6) and on ``V_c`` through the friction law (Eq. 7),
so they are invariant under a translation of both masses: the map acts on the
*bounded* coordinates ``(X_r, V_r, V_c)`` and the capsule position is carried
separately as the drift per period ``Delta X_c``. A capsule that progresses has
an unbounded ``X_c`` but a bounded (periodic) orbit of the map; the drift is
never treated as divergence.

Examples
--------
>>> from vibrocapsule import PWMExcitation, get_preset
>>> from vibrocapsule.analysis.poincare import stroboscopic_map
>>> pts, drift = stroboscopic_map(get_preset("case1"), PWMExcitation(0.1833, 16.0, 0.5),
...                               [0.0, 0.0, 0.0], periods=3)
>>> pts.shape, drift.shape
((4, 3), (3,))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..parameters import CapsuleParameters, PWMExcitation

#: Names of the bounded coordinates of the map, in column order.
BOUNDED_NAMES = ("X_r", "V_r", "V_c")
#: Names of the full state, in column order (as in :func:`vibrocapsule.simulate`).
STATE_NAMES = ("X_m", "X_c", "V_m", "V_c")
#: Every coordinate a user may name: the state, plus the relative ``X_r``, ``V_r``.
COORDINATE_NAMES = ("X_m", "X_c", "V_m", "V_c", "X_r", "V_r")
#: Fallback length scale when both gaps are zero. [m]
FALLBACK_LENGTH = 1e-3


def bounded_coordinates(states) -> np.ndarray:
    """``(X_r, V_r, V_c)`` of states ``(X_m, X_c, V_m, V_c)``.

    Parameters
    ----------
    states : array_like, shape (..., 4)
        Full states. [m, m, m/s, m/s]

    Returns
    -------
    ndarray, shape (..., 3)
        ``X_r = X_m - X_c`` [m], ``V_r = V_m - V_c`` [m/s], ``V_c`` [m/s].
    """
    s = np.asarray(states, dtype=float)
    return np.stack([s[..., 0] - s[..., 1], s[..., 2] - s[..., 3], s[..., 3]], axis=-1)


def full_state(points, X_c: float = 0.0) -> np.ndarray:
    """Full states ``(X_m, X_c, V_m, V_c)`` of bounded points with the capsule at ``X_c``.

    Parameters
    ----------
    points : array_like, shape (..., 3)
        ``(X_r, V_r, V_c)``. [m, m/s, m/s]
    X_c : float, default 0
        Capsule position to place the state at. [m]
    """
    b = np.asarray(points, dtype=float)
    xc = np.full(b.shape[:-1], float(X_c))
    return np.stack([xc + b[..., 0], xc, b[..., 1] + b[..., 2], b[..., 2]], axis=-1)


def coordinate(states, name: str) -> np.ndarray:
    """One named coordinate (``X_m, X_c, V_m, V_c, X_r, V_r``) of full states."""
    s = np.asarray(states, dtype=float)
    if name in STATE_NAMES:
        return s[..., STATE_NAMES.index(name)]
    if name == "X_r":
        return s[..., 0] - s[..., 1]
    if name == "V_r":
        return s[..., 2] - s[..., 3]
    raise ParameterError(
        f"unknown coordinate {name!r}; valid coordinates are {', '.join(COORDINATE_NAMES)}"
    )


def state_scales(params: CapsuleParameters, excitation: PWMExcitation) -> np.ndarray:
    """Characteristic sizes of ``(X_r, V_r, V_c)`` used to normalise distances.

    The length is the free play ``L = G_2 + G_3`` between the constraints of
    Fig. 5 (``1 mm`` if both gaps are zero) and the velocity ``2 pi f L``, the
    speed of a harmonic motion of amplitude ``L`` at the PWM frequency. A
    normalised distance of ``1e-6`` is then a few nanometres and micrometres
    per second for the prototype of Table 1.

    Returns
    -------
    ndarray, shape (3,)
        ``(L, 2 pi f L, 2 pi f L)``. [m, m/s, m/s]
    """
    L = params.G_2 + params.G_3
    if not L > 0:
        L = FALLBACK_LENGTH
    v = 2.0 * np.pi * excitation.f * L
    return np.array([L, v, v])


@dataclass(frozen=True)
class StroboscopicSamples:
    """Samples of the stroboscopic map along one run.

    Attributes
    ----------
    points : ndarray, shape (n + 1, 3)
        ``(X_r, V_r, V_c)`` at ``t = N T`` for ``N = 0..n``. [m, m/s, m/s]
    drift : ndarray, shape (n,)
        Capsule displacement over each period, ``X_c((N+1) T) - X_c(N T)``. [m]
    period : float
        Excitation period ``T``. [s]
    """

    points: np.ndarray
    drift: np.ndarray
    period: float

    @classmethod
    def from_result(cls, result) -> StroboscopicSamples:
        """The samples of a :class:`~vibrocapsule.SimulationResult`'s ``strobe``."""
        strobe = np.asarray(result.strobe, dtype=float)
        return cls(bounded_coordinates(strobe), np.diff(strobe[:, 1]), result.excitation.period)

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def velocity(self, last: int | None = None) -> float:
        """Average capsule velocity (Eq. 1) over the ``last`` periods (all by default). [m/s]"""
        d = self.drift if last is None else self.drift[-int(last):]
        return float(np.sum(d) / (d.size * self.period)) if d.size else 0.0


def stroboscopic_map(
    params: CapsuleParameters,
    excitation: PWMExcitation,
    point,
    *,
    periods: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Iterate the map ``periods`` times from one bounded point.

    Parameters
    ----------
    params, excitation : CapsuleParameters, PWMExcitation
    point : array_like, shape (3,)
        ``(X_r, V_r, V_c)`` at ``t = 0``. [m, m/s, m/s]
    periods : int, default 1
        Number of iterations.

    Returns
    -------
    points : ndarray, shape (periods + 1, 3)
        The orbit of the map, starting with ``point``.
    drift : ndarray, shape (periods,)
        ``Delta X_c`` over each period. [m]

    Raises
    ------
    SimulationError
        If the exact solver fails (Zeno chattering, event budget).
    """
    from ..errors import SimulationError
    from ..simulation import simulate

    result = simulate(params, excitation, transient_periods=0, periods=int(periods),
                      initial_state=full_state(np.asarray(point, dtype=float)),
                      record_events=False)
    if not result.success:
        raise SimulationError(result.message)
    samples = StroboscopicSamples.from_result(result)
    return samples.points, samples.drift
