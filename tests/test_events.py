"""Every logged event sits on its switching surface; no zone is entered unlogged."""

from __future__ import annotations

import numpy as np
import pytest

from vibrocapsule import PWMExcitation, get_preset, simulate
from vibrocapsule.core.forces import interaction_force_in_zone

from .conftest import PAPER_POINTS

ENTER = {"forward_enter": 1, "backward_enter": -1}
EXIT = {"forward_exit", "backward_exit"}


def replay_modes(result):
    """Yield (event index, name, zone after, pwm on after) by replaying the log."""
    zone, on = 0, True
    for i, name in enumerate(result.events.names):
        if name in ENTER:
            zone = ENTER[name]
        elif name in EXIT:
            zone = 0
        elif name == "pwm_on":
            on = True
        elif name == "pwm_off":
            on = False
        yield i, name, zone, on


@pytest.mark.parametrize(("name", "exc"), PAPER_POINTS)
def test_switching_function_vanishes_at_every_event(name, exc):
    p = get_preset(name)
    r = simulate(p, exc, transient_periods=0, periods=30)
    pa = p.as_array()
    P_f = p.static_friction
    ev = r.events
    assert len(ev) == ev.total
    prev_name = None
    checked = 0
    for i, kind, zone, on in replay_modes(r):
        X_m, X_c, V_m, V_c = ev.state[i]
        x_r, v_r = X_m - X_c, V_m - V_c
        F_i = interaction_force_in_zone(zone, x_r, v_r, exc.P_d if on else 0.0, pa)
        if kind.startswith("forward"):
            assert abs(x_r - p.G_2) <= 1e-15 + 1e-12 * p.G_2
        elif kind.startswith("backward"):
            assert abs(x_r + p.G_3) <= 1e-15
        elif kind == "stick":
            assert V_c == 0.0 and abs(F_i) <= P_f
        elif kind == "reverse":
            assert V_c == 0.0 and abs(F_i) > P_f
        elif kind.startswith("slip"):
            assert V_c == 0.0
            direction = 1 if kind == "slip_forward" else -1
            assert np.sign(-F_i) == direction
            if prev_name in ("pwm_on", "pwm_off") and ev.time[i] == ev.time[i - 1]:
                assert abs(F_i) > P_f  # unstuck by the jump of F_e at a PWM edge
            else:
                assert abs(abs(F_i) - P_f) <= 1e-9 * P_f  # |F_i| reached P_f
        else:
            T = exc.period
            phase = ev.time[i] / T - np.floor(ev.time[i] / T + 1e-9)
            expected = 0.0 if kind == "pwm_on" else exc.D
            assert phase == pytest.approx(expected, abs=1e-9)
        checked += 1
        prev_name = kind
    assert checked == len(ev) > 0


@pytest.mark.parametrize(("name", "exc"), PAPER_POINTS)
def test_no_constraint_zone_is_entered_without_a_logged_entry(name, exc):
    p = get_preset(name)
    T = exc.period
    t = np.linspace(0.0, 10 * T, 20001)
    r = simulate(p, exc, transient_periods=0, periods=10, t_eval=t)
    x_r = r.dense["X_m"] - r.dense["X_c"]
    times = r.events.time
    zones = np.array([z for _, _, z, _ in replay_modes(r)])
    # zone in force at each sample: that after the last event at or before it
    idx = np.searchsorted(times, t, side="right") - 1
    zone_at = np.where(idx >= 0, zones[np.maximum(idx, 0)], 0)
    tol = 1e-12
    assert np.all(zone_at[x_r > p.G_2 + tol] == 1)
    assert np.all(zone_at[x_r < -p.G_3 - tol] == -1)
    assert np.all(x_r[zone_at == 1] >= p.G_2 - tol)
    assert np.all(x_r[zone_at == -1] <= -p.G_3 + tol)


def test_rest_on_backward_surface_with_weak_forcing_terminates():
    """The default initial state lies on X_r = -G_3 = 0; a small PWM pushes the shaft off it
    and it falls back onto it every period, without re-detecting the same event."""
    p = get_preset("case1")
    r = simulate(p, PWMExcitation(P_d=0.01, f=2.0, D=0.5), transient_periods=0, periods=40)
    assert r.success
    assert r.n_events < 40 * 12
    assert r.average_velocity == 0.0  # 10 mN is far below P_f = 0.30 N


def test_stuck_capsule_does_not_move_while_force_below_static_friction():
    p = get_preset("case3")
    exc = PWMExcitation(P_d=0.2826, f=15.0, D=0.3)
    T = exc.period
    t = np.linspace(0.0, 8 * T, 8001)
    r = simulate(p, exc, transient_periods=0, periods=8, t_eval=t)
    F_i = p.M_m * r.dense["A_m"]
    stuck = (r.dense["V_c"] == 0.0) & (r.dense["A_c"] == 0.0)
    assert stuck.any()
    assert np.all(np.abs(F_i[stuck]) <= p.static_friction * (1 + 1e-12))
    # over each stuck run of samples the capsule position is constant
    edges = np.flatnonzero(np.diff(stuck.astype(int)))
    starts = np.r_[0, edges + 1]
    for a, b in zip(starts, np.r_[edges + 1, stuck.size], strict=True):
        if stuck[a]:
            assert np.ptp(r.dense["X_c"][a:b]) == 0.0
