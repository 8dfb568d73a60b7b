"""Performance indices of Section 2.3, Eqs. (1)-(4), and the energy ledger.

The functions work on plain numbers and arrays so that simulations and
recorded DAQ data (``vibrocapsule.experiment``) share them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def average_velocity(x_start: float, x_end: float, duration: float) -> float:
    """Average progression velocity, Eq. (1). [m/s]

    Parameters
    ----------
    x_start, x_end : float
        Capsule displacement at ``N_0 T`` and ``(N_0 + N_a) T``. [m]
    duration : float
        ``N_a T``. [s]
    """
    return (x_end - x_start) / duration


def solenoid_voltage(F_e, k_i: float, R_s: float):
    """Solenoid voltage ``U_s = F_e R_s / k_i`` that produces force ``F_e`` (Eq. (2)). [V]"""
    return np.asarray(F_e) * R_s / k_i if np.ndim(F_e) else F_e * R_s / k_i


def excitation_force_from_voltage(U_s, k_i: float, R_s: float):
    """``F_exp = k_i U_s / R_s``, Eq. (2). [N]"""
    return np.asarray(U_s) * k_i / R_s if np.ndim(U_s) else U_s * k_i / R_s


def pwm_average_power(P_d: float, D: float, k_i: float, R_s: float) -> float:
    """Eq. (3) for the ideal PWM of Eq. (5) over whole periods. [W]

    ``U_s = P_d R_s / k_i`` for a fraction ``D`` of each period, so
    ``P_avg = D (P_d R_s / k_i)^2 / R_s``.
    """
    u_on = P_d * R_s / k_i
    return D * u_on * u_on / R_s


def average_power_from_voltage(t, U_s, R_s: float, t_start: float, t_end: float) -> float:
    """Eq. (3) on sampled voltage: ``(1/(N_a T)) int U_s^2 / R_s dt`` (trapezoid rule). [W]"""
    t = np.asarray(t, dtype=float)
    u = np.asarray(U_s, dtype=float)
    grid = np.concatenate(([t_start], t[(t > t_start) & (t < t_end)], [t_end]))
    u_grid = np.interp(grid, t, u)
    return float(np.trapezoid(u_grid * u_grid / R_s, grid) / (t_end - t_start))


def efficiency(V_avg: float, P_avg: float) -> float:
    """Energy efficiency ``E_avg = V_avg / P_avg``, Eq. (4). [m/J]

    Returns 0.0 when ``P_avg == 0`` (no input power, hence no motion), so that
    results never hold NaN.
    """
    if P_avg == 0.0:
        return 0.0
    return V_avg / P_avg


@dataclass(frozen=True, slots=True)
class EnergyLedger:
    """Energy balance over the averaging window. [J]

    ``work_excitation = delta_mechanical + damping_loss + friction_loss`` holds
    exactly for the exact solver (up to rounding and quadrature).

    Attributes
    ----------
    work_excitation : float
        Work of ``F_e`` on the relative motion, ``int F_e V_r dt``.
    damping_loss : float
        ``int c V_r^2 dt``.
    friction_loss : float
        ``int P_f |V_c| dt`` over sliding phases.
    delta_kinetic : float
        Change of kinetic energy ``M_m V_m^2/2 + M_c V_c^2/2``.
    delta_spring : float
        Change of energy stored in the physical and constraint springs.
    """

    work_excitation: float
    damping_loss: float
    friction_loss: float
    delta_kinetic: float
    delta_spring: float

    @property
    def residual(self) -> float:
        """``work - losses - change of stored energy``; zero when the ledger closes. [J]"""
        return (
            self.work_excitation
            - self.damping_loss
            - self.friction_loss
            - self.delta_kinetic
            - self.delta_spring
        )

    @property
    def relative_residual(self) -> float:
        """``|residual|`` over the largest term of the ledger (0 when all are 0)."""
        scale = max(
            abs(self.work_excitation),
            abs(self.damping_loss),
            abs(self.friction_loss),
            abs(self.delta_kinetic),
            abs(self.delta_spring),
        )
        return abs(self.residual) / scale if scale > 0.0 else 0.0

    def to_dict(self) -> dict[str, float]:
        """Plain-dict form with the residual."""
        return {
            "work_excitation": self.work_excitation,
            "damping_loss": self.damping_loss,
            "friction_loss": self.friction_loss,
            "delta_kinetic": self.delta_kinetic,
            "delta_spring": self.delta_spring,
            "residual": self.residual,
        }
