"""The virtual rig: sensor models (noise, quantisation, clipping, edges) and seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibrocapsule import PWMExcitation, get_preset, simulate
from vibrocapsule.cli import main
from vibrocapsule.errors import ParameterError
from vibrocapsule.experiment import LVDT, Accelerometer, RigSensors, VoltageProbe, record_virtual
from vibrocapsule.experiment.virtual_rig import pwm_voltage
from vibrocapsule.io.recordings import read_recording

P = get_preset("case1")
EXC = PWMExcitation(P_d=0.2826, f=9.0, D=0.2)  # Fig. 7(b)
IDEAL = RigSensors(lvdt=LVDT(noise=0, resolution=0), accelerometer=Accelerometer(
    noise=0, resolution=0, range=1e9), voltage=VoltageProbe(noise=0, resolution=0, rise_time=0))


def _truth(rec):
    n = math.ceil(rec.time[-1] * EXC.f - 1e-9)
    return simulate(P, EXC, transient_periods=0, periods=n, t_eval=rec.time,
                    record_events=False)


def test_ideal_sensors_reproduce_the_simulation():
    rec = record_virtual(P, EXC, duration=2.0, sensors=IDEAL, seed=0)
    sim = _truth(rec)
    assert rec.n_samples == 2001 and rec.sampling_rate == 1000.0
    np.testing.assert_array_equal(rec.displacement, sim.dense["X_c"])
    np.testing.assert_array_equal(rec.acceleration, sim.dense["A_m"])
    u_on = EXC.P_d * P.R_s / P.k_i
    # samples exactly on a switching time are ambiguous (t = 1 s = 9 T here); skip them
    phase = np.mod(rec.time * EXC.f, 1.0)
    clear = np.minimum(np.minimum(phase, 1 - phase), np.abs(phase - EXC.D)) > 1e-9
    np.testing.assert_allclose(rec.voltage[clear], sim.dense["F_e"][clear] / EXC.P_d * u_on,
                               atol=1e-12)


def test_noise_level_quantisation_and_seeds():
    sensors = RigSensors(lvdt=LVDT(noise=5e-6, resolution=0.0))
    rec = record_virtual(P, EXC, duration=5.0, sensors=sensors, seed=3)
    sim = _truth(rec)
    err = rec.displacement - sim.dense["X_c"]
    n = err.size
    # sample std of n Gaussian draws: relative std error 1/sqrt(2n); allow 5 of them
    assert abs(err.std() / 5e-6 - 1) <= 5 / math.sqrt(2 * n)
    step = Accelerometer().resolution
    np.testing.assert_allclose(rec.acceleration / step, np.rint(rec.acceleration / step),
                               atol=1e-6)
    again = record_virtual(P, EXC, duration=5.0, sensors=sensors, seed=3)
    np.testing.assert_array_equal(again.displacement, rec.displacement)
    other = record_virtual(P, EXC, duration=5.0, sensors=sensors, seed=4)
    assert np.any(other.displacement != rec.displacement)
    # one sensor's settings do not change another's noise stream
    louder = RigSensors(lvdt=LVDT(noise=5e-6, resolution=0.0),
                        voltage=VoltageProbe(noise=0.05))
    mixed = record_virtual(P, EXC, duration=5.0, sensors=louder, seed=3)
    np.testing.assert_array_equal(mixed.displacement, rec.displacement)


def test_accelerometer_clips_at_its_range():
    g = 9.80665
    sensors = RigSensors(accelerometer=Accelerometer(noise=0.0, resolution=0.0, range=5 * g))
    rec = record_virtual(P, EXC, duration=2.0, sensors=sensors, seed=0)
    true = _truth(rec).dense["A_m"]
    over = np.abs(true) > 5 * g
    assert over.any()  # the impacts of Fig. 7(b) exceed 5 g
    np.testing.assert_array_equal(rec.acceleration[over], np.sign(true[over]) * 5 * g)
    np.testing.assert_array_equal(rec.acceleration[~over], true[~over])
    # the default +/-50 g sensor (Section 2.1) does not saturate at this point
    full = record_virtual(P, EXC, duration=2.0, sensors=IDEAL, seed=0)
    assert np.max(np.abs(full.acceleration)) < 50 * g


def test_case3_has_no_accelerometer():
    rec = record_virtual(get_preset("case3"), PWMExcitation(0.2826, 15.0, 0.3), duration=1.0,
                         sensors=RigSensors(accelerometer=None), seed=0)
    assert rec.acceleration is None


def test_voltage_edges_ramp_and_energy():
    exc = PWMExcitation(P_d=0.2826, f=10.0, D=0.3)
    tr, U = 2e-3, 3.7
    t = np.linspace(0.0, exc.period, 200_001)
    u = pwm_voltage(t, exc, U, tr)
    assert pwm_voltage(np.array([exc.D * exc.period]), exc, U, tr)[0] == pytest.approx(U / 2)
    assert pwm_voltage(np.array([0.5 * tr]), exc, U, tr)[0] == pytest.approx(U)
    # linear ramps centred on the edges lose tr/6 of U^2-time at each edge
    energy = np.trapezoid(u * u, t)
    assert energy == pytest.approx(U * U * (exc.D * exc.period - tr / 3), rel=1e-6)


def test_length_options():
    assert record_virtual(P, EXC, periods=9, sensors=IDEAL).time[-1] == pytest.approx(1.0)
    with pytest.raises(ParameterError, match="exactly one"):
        record_virtual(P, EXC)
    with pytest.raises(ParameterError, match="exactly one"):
        record_virtual(P, EXC, duration=1.0, periods=3)
    with pytest.raises(ParameterError, match="LVDT.noise"):
        LVDT(noise=-1.0)


@pytest.mark.parametrize("suffix", [".csv", ".tdms", ".lvm"])
def test_cli_record_each_format(tmp_path, suffix, capsys):
    out = tmp_path / f"rec{suffix}"
    assert main(["record", "--preset", "case1", "--amplitude", "0.2826", "--frequency", "9",
                 "--duty", "0.2", "--duration", "1", "--seed", "5", "--out", str(out)]) == 0
    rec = read_recording(out)
    ref = record_virtual(P, EXC, duration=1.0, seed=5)
    np.testing.assert_allclose(rec.displacement, ref.displacement, rtol=1e-9, atol=1e-15)
    assert "1001 samples" in capsys.readouterr().out
