"""The controller contract and the closed loop of exact k-period segments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibrocapsule import PWMExcitation, get_preset, simulate
from vibrocapsule.control import (
    PERFECT_SENSORS,
    Action,
    ActuatorLimits,
    ClosedLoop,
    OpenLoop,
    default_limits,
)
from vibrocapsule.control.sensors import SensorReader
from vibrocapsule.core import codes
from vibrocapsule.errors import ParameterError


def _run_constant(params, action, k, n_periods, initial_state=None):
    loop = ClosedLoop(params, default_limits(params), k=k, initial_action=action,
                      initial_state=initial_state)
    c = OpenLoop(action)
    while loop.n_periods < n_periods:
        loop.step(c(loop.observe(0.0)))
    return loop.result()


@pytest.mark.parametrize("name,action", [
    ("case1", Action(0.2826, 9.0, 0.2)),  # Fig. 7(b)
    ("case1", Action(0.1833, 16.0, 0.5)),  # Fig. 8
    ("standard", Action(0.07, 35.0, 0.375)),  # Fig. 14(b)
])
@pytest.mark.parametrize("k", [1, 8])
def test_constant_controller_reproduces_simulate(name, action, k):
    params = get_preset(name)
    r = _run_constant(params, action, k, 96)
    s = simulate(params, action.excitation(), transient_periods=0, periods=r.periods)
    assert r.success and r.periods == 96
    # same final state: segments restart at rising edges from the exact state, so only
    # the rounding of the time origin differs (1e-15 m here)
    scale = np.array([params.G_2, params.G_2, 1e-2, 1e-2])
    assert np.max(np.abs(r.final_state - s.final_state) / scale) < 1e-9
    # stroboscopic samples agree at every period boundary
    assert np.max(np.abs(r.states - s.strobe) / scale) < 1e-9
    # same energy: Eq. (3) over whole periods, and the mechanical ledger
    assert r.total_energy == pytest.approx(s.average_power * r.periods / action.f, rel=1e-12)
    assert r.work_excitation == pytest.approx(s.ledger.work_excitation, rel=1e-9, abs=1e-15)
    assert r.damping_loss == pytest.approx(s.ledger.damping_loss, rel=1e-9, abs=1e-15)
    assert r.friction_loss == pytest.approx(s.ledger.friction_loss, rel=1e-9, abs=1e-15)
    # the same events at the same times
    assert r.events.total == s.n_events
    assert np.array_equal(r.events.kind, s.events.kind)
    assert np.max(np.abs(r.events.time - s.events.time)) < 1e-12


def test_changing_operating_point_equals_two_simulations():
    params = get_preset("case1")
    a, b = Action(0.2826, 9.0, 0.2), Action(0.1024, 9.0, 0.5)
    loop = ClosedLoop(params, default_limits(params), k=10, initial_action=a)
    for act in (a, a, b, b, b):
        loop.step(act)
    r = loop.result()
    s1 = simulate(params, a.excitation(), transient_periods=0, periods=20)
    s2 = simulate(params, b.excitation(), transient_periods=0, periods=30,
                  initial_state=s1.final_state)
    assert np.max(np.abs(r.final_state - s2.final_state)) < 1e-12
    assert r.total_energy == pytest.approx(s1.average_power * 20 / 9 + s2.average_power * 30 / 9,
                                           rel=1e-12)
    assert r.t[-1] == pytest.approx(50 / 9.0, rel=1e-14)
    assert r.control_changes == 1


def test_limits_clip_bounds_and_rate():
    lim = ActuatorLimits(P_max=0.3, f_min=2.0, f_max=20.0, D_min=0.1, D_max=0.9, rate_P_d=0.1,
                         rate_f=5.0, rate_D=0.2)
    a = lim.apply(Action(1.0, 50.0, 0.99), Action(0.0, 10.0, 0.5), dt=0.5)
    assert (a.P_d, a.f, a.D, a.trigger) == (pytest.approx(0.05), pytest.approx(12.5),
                                            pytest.approx(0.6), None)
    assert lim.clip(Action(-1.0, 0.0, 0.0)) == Action(0.0, 2.0, 0.1)
    with pytest.raises(ParameterError, match="f_min"):
        ActuatorLimits(f_min=30.0, f_max=20.0)
    with pytest.raises(ParameterError, match="D_max"):
        ActuatorLimits(D_max=1.0)
    with pytest.raises(ParameterError, match="P_max"):
        ActuatorLimits(P_max=0.0)


def test_loop_applies_rate_limit():
    params = get_preset("case1")
    lim = ActuatorLimits(rate_P_d=0.09)  # N/s: 10 mN per period at 9 Hz
    loop = ClosedLoop(params, lim, k=1, initial_action=Action(0.0, 9.0, 0.5))
    for _ in range(5):
        loop.step(Action(0.3, 9.0, 0.5))
    P = loop.result().actions[:, 0]
    assert np.allclose(P, 0.01 * np.arange(1, 6))


def test_failure_is_data():
    params = get_preset("case1")
    loop = ClosedLoop(params, default_limits(params), k=4)
    loop.plant._budget = lambda f, k: 3  # an event budget that cannot be met
    loop.step(Action(0.2826, 9.0, 0.2))
    r = loop.result()
    assert not r.success and r.status == codes.STATUS_EVENT_BUDGET
    assert "event budget" in r.message
    assert np.all(np.isfinite(r.states))
    before = loop.n_periods
    loop.step(Action(0.2826, 9.0, 0.2))  # a failed loop does not advance
    assert loop.n_periods == before


def test_sensors_noise_model_and_seed():
    state = np.array([0.0123, 0.0100, 0.0, 0.0])
    reads = np.array([SensorReader(seed=s).read(state) for s in range(400)])
    # LVDT: 5 um white noise, 6.1 um quantisation step
    assert np.std(reads[:, 0]) == pytest.approx(math.hypot(5e-6, 0.4 / 2**16 / math.sqrt(12)),
                                                rel=0.15)
    assert np.mean(reads[:, 1]) == pytest.approx(0.0023, abs=1e-6)
    step = 0.4 / 2**16
    assert np.allclose(reads[:, 0] / step, np.round(reads[:, 0] / step))
    a, b = SensorReader(seed=7), SensorReader(seed=7)
    assert [a.read(state) for _ in range(5)] == [b.read(state) for _ in range(5)]
    exact = SensorReader(PERFECT_SENSORS).read(state)
    assert exact == (0.0100, pytest.approx(0.0023, abs=1e-15))


def test_oracle_state_only_on_request():
    params = get_preset("case1")
    loop = ClosedLoop(params, default_limits(params))
    assert loop.observe(0.0).state is None
    assert np.array_equal(loop.observe(0.0, oracle=True).state, np.zeros(4))


def test_bad_inputs():
    params = get_preset("case1")
    with pytest.raises(ParameterError, match="`k`"):
        ClosedLoop(params, default_limits(params), k=0)
    with pytest.raises(ParameterError, match="initial_state"):
        ClosedLoop(params, default_limits(params), initial_state=[0, 0, np.nan, 0])
    with pytest.raises(ParameterError, match="excitation amplitude|P_d|D"):
        Action(0.1, 9.0, 1.5).excitation()
    assert PWMExcitation(0.1, 9.0, 0.5) == Action(0.1, 9.0, 0.5).excitation()


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_actions = st.builds(Action, st.sampled_from([0.0, 0.1, 0.2, 0.34]),
                     st.sampled_from([5.0, 9.0, 16.0]), st.sampled_from([0.2, 0.5, 0.8]))


@settings(max_examples=8, deadline=None)
@given(schedule=st.lists(st.tuples(_actions, st.integers(1, 6)), min_size=1, max_size=5))
def test_any_schedule_equals_chained_simulations(schedule):
    """Property: the closed loop of any schedule is the chain of simulate() calls."""
    params = get_preset("case1")
    state = np.zeros(4)
    energy = 0.0
    for action, k in schedule:
        loop_seg = simulate(params, action.excitation(), transient_periods=0, periods=k,
                            initial_state=state)
        state = loop_seg.final_state
        energy += loop_seg.average_power * k / action.f
    loop = ClosedLoop(params, default_limits(params), k=1)
    for action, k in schedule:
        for _ in range(k):
            loop.step(action)
    r = loop.result()
    assert r.success
    assert np.max(np.abs(r.final_state - state)) < 1e-11
    assert r.total_energy == pytest.approx(energy, rel=1e-12, abs=1e-15)


def test_impact_triggered_switch_off_is_at_the_impact():
    """Event-level law: each period's falling edge is the solver's forward-impact event."""
    params = get_preset("standard")
    lim = default_limits(params)
    a = Action(0.07, 32.8, 0.95, trigger="forward_impact")
    loop = ClosedLoop(params, lim, k=40, sensors=PERFECT_SENSORS)
    loop.step(a)
    r = loop.result()
    assert r.success and r.periods == 40
    T = 1.0 / 32.8
    ev = r.events
    off = ev.of_kind("pwm_off")
    hits = ev.of_kind("forward_enter")
    assert off.size == 40
    n_triggered = 0
    for n in range(40):
        t_off = off[n]
        in_period = hits[(hits >= n * T - 1e-12) & (hits < (n + 1) * T)]
        first = in_period[0] if in_period.size else None
        D = r.actions[n, 2]
        if first is not None and first <= t_off + 1e-12:
            # the edge coincides with the first impact (to the rounding of (n + D) T)
            assert abs(t_off - first) < 1e-12 or D == pytest.approx(lim.D_min)
            n_triggered += 1
        else:
            assert D == pytest.approx(0.95)  # no impact while on: the longest on-time
    assert n_triggered >= 30  # the law is active in (almost) every period
    # energy of Eq. (3) with each period's effective duty
    P_on = (0.07 * params.R_s / params.k_i) ** 2 / params.R_s
    assert r.total_energy == pytest.approx(np.sum(r.actions[:, 2]) * P_on * T, rel=1e-12)
    # the record is a plain PWM chain: simulate period by period with those duties agrees
    state = np.zeros(4)
    for n in range(40):
        state = simulate(params, PWMExcitation(0.07, 32.8, float(r.actions[n, 2])),
                         transient_periods=0, periods=1, initial_state=state).final_state
    assert np.max(np.abs(state - r.final_state)) < 1e-12
    # one command, many effective duties: one decision, no control change
    assert r.control_changes == 0 and r.commands.shape == (1, 4)


def test_unknown_trigger_is_an_error():
    with pytest.raises(ParameterError, match="trigger"):
        Action(0.1, 9.0, 0.5, trigger="backward_impact")


@pytest.mark.parametrize(("trigger", "D_max", "level_over_G2"),
                         [("relative_above", 0.5, 0.5), ("relative_below", 0.9, 0.765)])
def test_level_triggered_switch_off_is_at_the_crossing(trigger, D_max, level_over_G2):
    """A level of X_r is located exactly: each period's falling edge is where X_r crosses it.

    Oracle: the recorded run is a plain PWM chain, so dense output of `simulate` with each
    period's effective duty gives X_r at every falling edge; where the law fired, that is
    the level (to rounding) and X_r was on the near side of it since the rising edge.
    """
    import dataclasses

    params = get_preset("case1")
    # a short minimum on-time, so that early crossings are not clipped to it
    lim = dataclasses.replace(default_limits(params), D_min=0.001)
    # above: from about 0.6 mm at each rising edge the mass rises through 1.7 mm; below:
    # pressed against the forward constraint (D up to 0.9) it rebounds through 2.6 mm
    level = level_over_G2 * params.G_2
    a = Action(0.2826, 9.0, D_max, trigger=trigger, trigger_level=level)
    loop = ClosedLoop(params, lim, k=12, sensors=PERFECT_SENSORS)
    loop.step(a)
    r = loop.result()
    assert r.success and r.periods == 12
    T = 1.0 / 9.0
    state = np.zeros(4)
    fired = 0
    for n in range(12):
        D = float(r.actions[n, 2])
        exc = PWMExcitation(0.2826, 9.0, D)
        t = np.linspace(0.0, D * T, 2001)
        run = simulate(params, exc, transient_periods=0, periods=1, initial_state=state,
                       t_eval=t)
        x_r = run.dense["X_m"] - run.dense["X_c"]
        if lim.D_min + 1e-12 < D < D_max - 1e-12:  # fired (not clipped to D_min)
            assert abs(x_r[-1] - level) < 1e-9 * max(1e-3, abs(level))
            near = x_r[:-1] < level + 1e-12 if trigger == "relative_above" \
                else x_r[:-1] > level - 1e-12
            assert np.all(near)
            fired += 1
        state = run.final_state
    assert fired >= 4
    assert np.max(np.abs(state - r.final_state)) < 1e-12


def test_forward_impact_equals_the_level_trigger_at_the_constraint():
    """The probe model (a zero-stiffness constraint at the level) finds the real impact."""
    params = get_preset("standard")
    lim = default_limits(params)
    runs = []
    for a in (Action(0.07, 32.8, 0.95, trigger="forward_impact"),
              Action(0.07, 32.8, 0.95, trigger="relative_above", trigger_level=params.G_2)):
        loop = ClosedLoop(params, lim, k=20, sensors=PERFECT_SENSORS)
        loop.step(a)
        runs.append(loop.result())
    assert np.array_equal(runs[0].actions[:, 2], runs[1].actions[:, 2])
    assert np.array_equal(runs[0].final_state, runs[1].final_state)


def test_trigger_levels_are_validated():
    with pytest.raises(ParameterError, match="trigger_level"):
        Action(0.1, 9.0, 0.5, trigger="relative_above")
    with pytest.raises(ParameterError, match="trigger_level"):
        Action(0.1, 9.0, 0.5, trigger="relative_above", trigger_level=math.nan)
    with pytest.raises(ParameterError, match="trigger_level"):
        Action(0.1, 9.0, 0.5, trigger_level=1e-3)
    params = get_preset("case1")
    loop = ClosedLoop(params, default_limits(params), k=1, sensors=PERFECT_SENSORS)
    with pytest.raises(ParameterError, match=r"\(-G_3, G_2\]"):
        loop.step(Action(0.2826, 9.0, 0.5, trigger="relative_above",
                         trigger_level=2 * params.G_2))


@pytest.mark.parametrize("bad", ["abc", [0.0, 0.0, 0.0], [np.nan, 0.0, 0.0, 0.0], {"X_m": 0}])
def test_closed_loop_and_environment_refuse_a_bad_initial_state(bad):
    pytest.importorskip("gymnasium")
    from vibrocapsule.control.env import CapsuleEnv

    params = get_preset("standard")
    with pytest.raises(ParameterError, match="`initial_state` must be four finite numbers"):
        ClosedLoop(params, default_limits(params), initial_state=bad)
    with pytest.raises(ParameterError, match="`initial_state` must be four finite numbers"):
        CapsuleEnv(params).reset(seed=0, options={"initial_state": bad})
