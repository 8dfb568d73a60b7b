"""Physics invariants over random valid parameters and excitations (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vibrocapsule import CapsuleParameters, PWMExcitation, simulate


def _floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _zero_or(lo, hi):
    """Exactly zero, or a physically meaningful magnitude in [lo, hi].

    Tiny non-zero stiffness or damping (say c = 1e-38 N s/m) makes the particular
    solution of a mode ill-conditioned; see "Numerical limits" in docs/design.md.
    """
    return st.one_of(st.just(0.0), _floats(lo, hi))


params_strategy = st.builds(
    CapsuleParameters,
    M_c=_floats(0.002, 0.2),
    M_m=_floats(0.001, 0.05),
    mu=_zero_or(0.01, 0.6),
    G_1=_zero_or(1e-5, 1e-3),
    G_2=_zero_or(1e-5, 5e-3),
    G_3=_zero_or(1e-5, 2e-3),
    k_1=_zero_or(1.0, 200.0),
    k_2=_zero_or(10.0, 3e4),
    k_3=_zero_or(10.0, 3e4),
    c=_zero_or(0.01, 2.0),
    k_i=_floats(0.01, 0.1),
    R_s=_floats(0.1, 5.0),
)
excitation_strategy = st.builds(
    PWMExcitation, P_d=_floats(0.0, 0.5), f=_floats(0.5, 40.0), D=_floats(0.05, 0.95)
)

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(params_strategy, excitation_strategy)
def test_random_runs_finish_finite_and_the_ledger_closes(params, exc):
    T = exc.period
    t = np.linspace(0.0, 6 * T, 601)
    r = simulate(params, exc, transient_periods=2, periods=4, t_eval=t)
    assert r.success, r.message
    for name, values in r.dense.items():
        assert np.all(np.isfinite(values)), name
    assert np.all(np.isfinite(r.final_state))
    assert np.isfinite(r.average_velocity) and np.isfinite(r.efficiency)
    led = r.ledger
    # the terms are differences of energies of size ~ kinetic energy and P_d |X_r|:
    # rounding is relative to those, not to the (possibly tiny) differences
    x_r = r.dense["X_m"] - r.dense["X_c"]
    kinetic = 0.5 * (params.M_m * r.dense["V_m"] ** 2 + params.M_c * r.dense["V_c"] ** 2)
    scale = max(abs(led.work_excitation), abs(led.damping_loss), abs(led.friction_loss),
                abs(led.delta_kinetic), abs(led.delta_spring), exc.P_d * np.max(np.abs(x_r)),
                np.max(kinetic))
    assert abs(led.residual) <= 1e-9 * scale + 1e-18


@SETTINGS
@given(params_strategy, excitation_strategy)
def test_stuck_capsule_stays_put(params, exc):
    T = exc.period
    t = np.linspace(0.0, 4 * T, 801)
    r = simulate(params, exc, transient_periods=0, periods=4, t_eval=t)
    assert r.success, r.message
    ev = r.events
    # between a stick event and the next event that can unstick it, X_c is constant
    names = ev.names
    for i, name in enumerate(names):
        if name != "stick":
            continue
        later = [j for j in range(i + 1, len(names)) if names[j].startswith("slip")]
        t_end = ev.time[later[0]] if later else t[-1]
        inside = (t > ev.time[i]) & (t < t_end)
        assert np.all(r.dense["X_c"][inside] == ev.state[i, 1])
        assert np.all(r.dense["V_c"][inside] == 0.0)
        F_i = params.M_m * r.dense["A_m"][inside]
        assert np.all(np.abs(F_i) <= params.static_friction * (1 + 1e-9) + 1e-15)


@settings(max_examples=40, deadline=None)
@given(params_strategy, excitation_strategy)
def test_zero_friction_conserves_momentum(params, exc):
    params = params.replace(mu=0.0)
    T = exc.period
    t = np.linspace(0.0, 3 * T, 301)
    x0 = (0.0, 0.0, 0.01, -0.002)
    r = simulate(params, exc, transient_periods=0, periods=3, t_eval=t, initial_state=x0)
    assert r.success
    mom = params.M_m * r.dense["V_m"] + params.M_c * r.dense["V_c"]
    scale = params.M_m * np.max(np.abs(r.dense["V_m"])) + params.M_c * np.max(
        np.abs(r.dense["V_c"]))
    assert np.max(np.abs(mom - (params.M_m * 0.01 - params.M_c * 0.002))) <= 1e-11 * scale


@settings(max_examples=40, deadline=None)
@given(params_strategy, st.floats(0.5, 40.0), st.floats(0.05, 0.95))
def test_zero_forcing_from_rest_gives_zero_motion(params, f, D):
    params = params.replace(G_1=0.0)  # no pre-load: rest is an equilibrium
    r = simulate(params, PWMExcitation(P_d=0.0, f=f, D=D), transient_periods=1, periods=2,
                 t_eval=np.linspace(0.0, 3.0 / f, 31))
    assert r.success
    assert all(np.all(v == 0.0) for v in r.dense.values())
