"""The paper's method: explicit first-order Euler with a fixed step (Section 4).

The step is ``T / steps_per_period`` (the paper uses ``T/10^4``). A "condition
loop" picks the branch of Eq. (6) from the relative displacement at the start
of each step, and the friction branch of Eq. (7) from ``V_c`` and ``F_i``.
Where the paper is silent we choose: when a sliding capsule's velocity would
change sign within a step (and ``P_f > 0``), it is set to exactly zero, so that
the next step can apply the stick test ``|F_i| <= P_f`` of Eq. (7). Impacts are
counted as steps whose start lies in a constraint zone that the previous step
did not. Integrals of the energy ledger use the left-point rule, so Euler's
ledger closes only to O(step).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .codes import (
    I_C,
    I_G2,
    I_G3,
    I_MC,
    I_MM,
    N_SUMMARY,
    S_BACKWARD_IMPACTS,
    S_DAMPING_LOSS,
    S_ENERGY_END,
    S_ENERGY_START,
    S_EVENTS,
    S_FORWARD_IMPACTS,
    S_FRICTION_LOSS,
    S_KINETIC_END,
    S_KINETIC_START,
    S_ON_TIME,
    S_STICK_PHASES,
    S_STUCK_TIME,
    S_T_END,
    S_WORK_EXCITATION,
    S_XC_WINDOW_END,
    S_XC_WINDOW_START,
    STATUS_NONFINITE,
    STATUS_OK,
)
from .forces import (
    contact_zone,
    interaction_force_in_zone,
    kinetic_energy,
    spring_energy,
    static_friction,
)


@jit
def run_euler(p, P_d, f, D, state0, n_transient, n_window, steps_per_period, t_out, dense,
              strobe):
    """Fixed-step explicit Euler integration of Eq. (8) from ``t = 0``.

    Parameters are as for :func:`vibrocapsule.core.exact.run_exact`, plus
    ``steps_per_period`` (the step is ``T / steps_per_period``). Dense output is
    linear interpolation between steps.

    Returns
    -------
    status : int
    summary : ndarray, shape (N_SUMMARY,)
    state : ndarray, shape (4,)
    """
    summary = np.zeros(N_SUMMARY)
    T = 1.0 / f
    dt = T / steps_per_period
    M_m = p[I_MM]
    M_c = p[I_MC]
    c = p[I_C]
    G_2 = p[I_G2]
    G_3 = p[I_G3]
    P_f = static_friction(p)
    on_steps = D * steps_per_period  # step j is "on" when its start lies in [N T, N T + D T)
    xm, xc, vm, vc = state0[0], state0[1], state0[2], state0[3]
    n_periods = n_transient + n_window
    status = STATUS_OK
    i_out = 0
    n_out = t_out.shape[0]
    prev_zone = contact_zone(xm - xc, G_2, G_3)
    prev_stuck = False
    # window accumulators, kept in locals for speed
    n_fwd = 0.0
    n_bwd = 0.0
    n_stick = 0.0
    work = 0.0
    damping = 0.0
    friction = 0.0
    stuck_time = 0.0
    on_time = 0.0
    n_done = 0
    for n in range(n_periods + 1):
        x = xm - xc
        strobe[n, 0] = xm
        strobe[n, 1] = xc
        strobe[n, 2] = vm
        strobe[n, 3] = vc
        if n == n_transient:
            summary[S_XC_WINDOW_START] = xc
            summary[S_ENERGY_START] = kinetic_energy(vm, vc, p) + spring_energy(x, p)
            summary[S_KINETIC_START] = kinetic_energy(vm, vc, p)
        if n == n_periods:
            break
        if not (np.isfinite(xm) and np.isfinite(xc) and np.isfinite(vm) and np.isfinite(vc)):
            status = STATUS_NONFINITE
            break
        in_window = n >= n_transient
        t_period = n * T
        for j in range(steps_per_period):
            x = xm - xc
            v = vm - vc
            on = j < on_steps
            F_e = P_d if on else 0.0
            zone = contact_zone(x, G_2, G_3)
            F_i = interaction_force_in_zone(zone, x, v, F_e, p)
            stuck = False
            if vc > 0.0:
                F_f = -P_f
            elif vc < 0.0:
                F_f = P_f
            elif abs(F_i) <= P_f:
                F_f = F_i
                stuck = True
            else:
                F_f = P_f if F_i > 0.0 else -P_f
            a_m = F_i / M_m
            a_c = 0.0 if stuck else (-F_i + F_f) / M_c
            if in_window:
                if zone == 1 and prev_zone != 1:
                    n_fwd += 1.0
                if zone == -1 and prev_zone != -1:
                    n_bwd += 1.0
                if stuck and not prev_stuck:
                    n_stick += 1.0
                work += F_e * v * dt
                damping += c * v * v * dt
                friction += P_f * abs(vc) * dt
                if stuck:
                    stuck_time += dt
                if on:
                    on_time += dt
            prev_zone = zone
            prev_stuck = stuck
            if i_out < n_out:
                # dense output by linear interpolation on [t_k, t_k + dt]
                t_k = t_period + j * dt
                while i_out < n_out and t_out[i_out] <= t_k + dt:
                    w = (t_out[i_out] - t_k) / dt
                    if w < 0.0:
                        w = 0.0
                    dense[i_out, 0] = xm + w * dt * vm
                    dense[i_out, 1] = xc + w * dt * vc
                    dense[i_out, 2] = vm + w * dt * a_m
                    dense[i_out, 3] = vc + w * dt * a_c
                    dense[i_out, 4] = a_m
                    dense[i_out, 5] = a_c
                    dense[i_out, 6] = F_e
                    i_out += 1
            vc_new = vc + a_c * dt
            if P_f > 0.0 and vc != 0.0 and vc_new * vc < 0.0:
                vc_new = 0.0
            xm += vm * dt
            xc += vc * dt
            vm += a_m * dt
            vc = vc_new
        n_done = n + 1
    if not (np.isfinite(xm) and np.isfinite(xc) and np.isfinite(vm) and np.isfinite(vc)):
        status = STATUS_NONFINITE
    summary[S_FORWARD_IMPACTS] = n_fwd
    summary[S_BACKWARD_IMPACTS] = n_bwd
    summary[S_STICK_PHASES] = n_stick
    summary[S_WORK_EXCITATION] = work
    summary[S_DAMPING_LOSS] = damping
    summary[S_FRICTION_LOSS] = friction
    summary[S_STUCK_TIME] = stuck_time
    summary[S_ON_TIME] = on_time
    summary[S_T_END] = n_done * T
    summary[S_XC_WINDOW_END] = xc
    summary[S_ENERGY_END] = kinetic_energy(vm, vc, p) + spring_energy(xm - xc, p)
    summary[S_KINETIC_END] = kinetic_energy(vm, vc, p)
    summary[S_EVENTS] = 0.0
    state = np.empty(4)
    state[0] = xm
    state[1] = xc
    state[2] = vm
    state[3] = vc
    return status, summary, state
