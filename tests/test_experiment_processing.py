"""Eqs. (1)-(4) on recordings: PWM detection, the virtual-rig round trip, batch tables.

The round trip is parameters -> virtual rig -> file (each format) -> reader ->
processing, compared with the simulation's own V_avg, P_avg, E_avg. The bounds
are derived from the sensor model, term by term (see ``_bounds``), not tuned.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from vibrocapsule import PWMExcitation, get_preset, simulate
from vibrocapsule.cli import main
from vibrocapsule.errors import DataFileError, ParameterError
from vibrocapsule.experiment import (
    Recording,
    RigSensors,
    detect_pwm,
    process_recording,
    process_recordings,
    record_virtual,
    runs_to_dataset,
    runs_to_frame,
)
from vibrocapsule.io.recordings import read_recording, write_recording

H = 1e-3  # DAQ sample interval of the rig (1 kHz, Section 2.2) [s]


def _steps(t, f, D, phase=0.0, u_on=3.7):
    """Ideal PWM of Eq. (5) sampled at ``t`` (independent of the package)."""
    x = np.mod((t - phase) * f, 1.0)
    return np.where(x < D, u_on, 0.0)


@pytest.mark.parametrize(("f", "D", "phase"), [(9.0, 0.2, 0.0), (15.3, 0.35, 0.0123),
                                               (17.77, 0.5, 0.0301), (2.0, 0.05, 0.2)])
def test_detect_pwm_on_ideal_steps(f, D, phase):
    t = np.arange(0.0, 6.0, H)
    d = detect_pwm(t, _steps(t, f, D, phase))
    T = 1 / f
    n_max = int((t[-1] - phase) / T) - 1
    # each edge lies inside its sample interval [t_i, t_i + h]: the first and last
    # rising edges, n_max periods apart, pin T within (h + eps) / n_max; each
    # intercept lies in its first edge's interval with the truth (error <= h), so
    # D = (a_f - a_r) / T errs by <= 2 h / T; the phase is the intercept moved back
    # by at most one period (error <= h + |dT|)
    eps = 1e-3 * H
    assert abs(1 / d.frequency - T) <= (H + eps) / n_max
    assert abs(d.duty - D) <= 2 * (H + eps) / T
    assert abs((d.phase - phase + T / 2) % T - T / 2) <= (H + eps) * (1 + 1 / n_max)
    assert d.u_on == pytest.approx(3.7) and d.u_off == pytest.approx(0.0)


def test_detect_pwm_rejects_constant_and_noise():
    t = np.arange(0.0, 1.0, H)
    with pytest.raises(DataFileError, match="constant voltage"):
        detect_pwm(t, np.full(t.size, 3.7), source="flat.csv")
    rng = np.random.default_rng(0)
    with pytest.raises(DataFileError, match="flat.csv: channel 'voltage': no PWM edges"):
        detect_pwm(t, 3.7 + rng.normal(0, 0.01, t.size), source="flat.csv")


def test_detect_pwm_needs_two_rising_edges():
    t = np.arange(0.0, 1.0, H)
    with pytest.raises(DataFileError, match="at least 2 rising"):
        detect_pwm(t, _steps(t, 1.0, 0.5, phase=0.3))


def _fine_extremes(params, exc, periods):
    """max |V_c| over the run, bounded above from a 20 kHz sampling [m/s]."""
    dt = 5e-5
    t = np.arange(0.0, periods * exc.period, dt)
    r = simulate(params, exc, transient_periods=0, periods=periods, t_eval=t,
                 record_events=False)
    return float(np.max(np.abs(r.dense["V_c"])) + np.max(np.abs(r.dense["A_c"])) * dt / 2)


def _bounds(params, exc, sensors, sim, n0, na, window_shift):
    """Worst-case |measured - simulated| of V_avg, P_avg from the sensor model.

    V_avg (Eq. (1)) uses two interpolated LVDT samples:
      noise: the two ends' interpolated noise has std <= sqrt(2) sigma_x -> 5 sigma;
      quantisation: <= q_x / 2 per end; linear interpolation of X_c between samples:
      <= max|V_c| h / 2 per end (Lipschitz); window misplacement ``window_shift``:
      <= max|V_c| shift per end.
    P_avg (Eq. (3)) is the trapezoid rule on sampled U_s:
      edges: computed exactly for the noise-free ramped PWM (the sampling of the
      edges, independent of the package), compared with the ideal D U^2 / R_s;
      noise: the term linear in the noise has std <= 2 sigma_v U h sqrt(M) -> 5 sigma;
      the quadratic terms and the quantisation are bounded by their worst case;
      misplacement: the integrand is <= U^2 / R_s over ``window_shift`` at each end.
    """
    T = exc.period
    h = 1 / sensors.sampling_rate
    lv, vp = sensors.lvdt, sensors.voltage
    vmax = _fine_extremes(params, exc, n0 + na + 1)
    dur = na * T
    b_v = (5 * math.sqrt(2) * lv.noise + lv.resolution + 2 * vmax * (h / 2 + window_shift)) / dur
    U = exc.P_d * params.R_s / params.k_i
    t0, t1 = n0 * T, (n0 + na) * T
    t = np.arange(0.0, (n0 + na + 1) * T, h)
    x = np.mod(t, T)
    tr = vp.rise_time

    def ramp(z):
        return np.clip(z / tr + 0.5, 0.0, 1.0)

    clean = U * (ramp(x) + ramp(x - T) - ramp(x - exc.D * T))
    grid = np.concatenate(([t0], t[(t > t0) & (t < t1)], [t1]))
    u = np.interp(grid, t, clean)
    p_clean = np.trapezoid(u * u, grid) / (params.R_s * dur)
    m = grid.size
    sv, q = vp.noise, vp.resolution
    b_noise = (5 * 2 * sv * U * h * math.sqrt(m) + dur * (U * q + 3 * (2 * sv**2 + q**2 / 2))) \
        / (params.R_s * dur)
    b_shift = 2 * window_shift * U * U / (params.R_s * dur)
    b_p = abs(p_clean - sim.average_power) + b_noise + b_shift
    return b_v, b_p


CONFIGS = [
    ("case1", PWMExcitation(P_d=0.2826, f=9.0, D=0.2), 10, 50),  # Fig. 7(b)
    ("case2", PWMExcitation(P_d=0.2758, f=18.5, D=0.5), 20, 60),  # Fig. 9(c)/10
    ("case3", PWMExcitation(P_d=0.2826, f=15.0, D=0.3), 10, 40),  # Fig. 11(c), no accel.
]


@pytest.mark.parametrize("suffix", [".csv", ".tdms", ".lvm"])
@pytest.mark.parametrize(("preset", "exc", "n0", "na"), CONFIGS,
                         ids=[c[0] for c in CONFIGS])
def test_round_trip_reproduces_simulation(tmp_path, suffix, preset, exc, n0, na):
    params = get_preset(preset)
    sensors = RigSensors(accelerometer=None) if preset == "case3" else RigSensors()
    rec = record_virtual(params, exc, periods=n0 + na + 1, sensors=sensors, seed=7)
    path = write_recording(rec, tmp_path / f"run{suffix}")
    back = read_recording(path)
    run = process_recording(back, params, transient_periods=n0, periods=na)
    sim = simulate(params, exc, transient_periods=n0, periods=na)
    T = exc.period
    # the detected window: each period start lies within its sample interval
    shift = max(abs(run.window_start - n0 * T), abs(run.window_end - (n0 + na) * T))
    assert shift <= H / 2
    b_v, b_p = _bounds(params, exc, sensors, sim, n0, na, shift)
    b_v += abs(sim.average_velocity) * abs(run.frequency / exc.f - 1)
    assert abs(run.average_velocity - sim.average_velocity) <= b_v
    assert abs(run.average_power - sim.average_power) <= b_p
    # Eq. (4) by interval arithmetic on the two bounds
    lo = (sim.average_velocity - b_v) / (sim.average_power + b_p)
    hi = (sim.average_velocity + b_v) / (sim.average_power - b_p)
    assert lo <= run.efficiency <= hi
    # Eq. (2): the ON plateau is the mean of noisy, quantised samples of U exactly
    U = exc.P_d * params.R_s / params.k_i
    n_on = exc.D * rec.duration * rec.sampling_rate
    b_u = 5 * sensors.voltage.noise / math.sqrt(0.5 * n_on) + sensors.voltage.resolution / 2
    assert abs(run.voltage_on - U) <= b_u
    assert run.amplitude == pytest.approx(run.voltage_on * params.k_i / params.R_s)
    assert run.periods == na and run.transient_periods == n0


def test_window_defaults_and_errors():
    params = get_preset("case1")
    exc = PWMExcitation(P_d=0.2826, f=9.0, D=0.2)
    rec = record_virtual(params, exc, duration=3.0, seed=1)
    run = process_recording(rec, params, transient_periods=3)
    assert run.periods == 27 - 3  # every whole period left in 3 s at 9 Hz
    with pytest.raises(DataFileError, match="recording too short"):
        process_recording(rec, params, transient_periods=20, periods=10)
    with pytest.raises(ParameterError, match="transient_periods"):
        process_recording(rec, params, transient_periods=-1)
    with pytest.raises(ParameterError, match="k_i and R_s"):
        process_recording(rec)


def test_given_frequency_and_duty_override_detection():
    params = get_preset("case1")
    exc = PWMExcitation(P_d=0.2826, f=9.0, D=0.2)
    rec = record_virtual(params, exc, duration=3.0, seed=1)
    run = process_recording(rec, params, frequency=9.0, duty=0.2, phase=0.0, periods=20)
    assert (run.frequency, run.duty, run.window_start) == (9.0, 0.2, 0.0)
    assert run.window_end == pytest.approx(20 / 9.0)


def test_batch_table_frame_and_dataset(tmp_path):
    params = get_preset("case1")
    recs = [record_virtual(params, PWMExcitation(0.2826, f, 0.5), duration=2.0, seed=i,
                           source=f"run{i}") for i, f in enumerate((5.0, 9.0, 13.0))]
    runs = process_recordings(recs, params, transient_periods=2)
    single = [process_recording(r, params, transient_periods=2) for r in recs]
    assert [r.to_dict() for r in runs] == [r.to_dict() for r in single]
    frame = runs_to_frame(runs)
    assert list(frame["file"]) == ["run0", "run1", "run2"]
    np.testing.assert_array_equal(frame["average_velocity"],
                                  [r.average_velocity for r in single])
    ds = runs_to_dataset(runs)
    assert ds.sizes["run"] == 3 and ds["efficiency"].attrs["units"] == "m/J"
    ds.to_netcdf(tmp_path / "t.nc", engine="h5netcdf")
    back = xr.open_dataset(tmp_path / "t.nc", engine="h5netcdf")
    np.testing.assert_array_equal(back["average_power"], ds["average_power"])
    back.close()


def test_cli_process_json_table_and_csv(tmp_path, capsys):
    params = get_preset("case1")
    files = []
    for i, suffix in enumerate((".csv", ".tdms", ".lvm")):
        rec = record_virtual(params, PWMExcitation(0.2826, 9.0, 0.2), duration=2.0, seed=i)
        files.append(str(write_recording(rec, tmp_path / f"r{i}{suffix}")))
    assert main(["process", *files, "--transient", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    keys = {"file", "frequency", "duty", "amplitude", "average_velocity", "average_power",
            "efficiency"}
    assert [r["file"] for r in out["runs"]] == files
    for row, f in zip(out["runs"], files, strict=True):
        assert keys <= set(row)
        expect = process_recording(read_recording(f), params, transient_periods=2)
        assert row["average_velocity"] == expect.average_velocity
        assert row["efficiency"] == expect.efficiency
    table = tmp_path / "table.csv"
    assert main(["process", *files, "--transient", "2", "--out", str(table)]) == 0
    text = capsys.readouterr().out
    assert "V_avg [mm/s]" in text and "E_avg [mm/J]" in text
    assert table.read_text().splitlines()[0].startswith("file,frequency,duty,amplitude")


def test_cli_process_user_error_exits_2(tmp_path, capsys):
    assert main(["process", str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv" in capsys.readouterr().err


def test_recording_to_frame_and_dataset():
    t = np.arange(5) * 1e-3
    rec = Recording(t, t * 2, None, t * 0 + 1.0)
    assert list(rec.to_frame().columns) == ["displacement", "voltage"]
    ds = rec.to_dataset()
    assert ds["displacement"].attrs["units"] == "m"


def test_detect_pwm_falls_back_to_least_squares_under_jitter():
    # edges jittered by 1 ms rms: no (T, phase) fits every sample interval, so the
    # least-squares line is used; its slope error is ~ jitter / sqrt(sum (n - n_mean)^2)
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 5.0, H)
    f, D, n = 9.0, 0.3, 46
    rise = np.arange(n) / f + rng.normal(0, 1e-3, n)
    fall = rise + D / f + rng.normal(0, 1e-3, n)
    u = np.zeros_like(t)
    for a, b in zip(rise, fall, strict=True):
        u[(t >= a) & (t < b)] = 3.7
    d = detect_pwm(t, u)
    lo, hi = d.timing.period_range
    assert lo == hi  # the fallback: a single period
    k = np.arange(n)
    sigma_T = math.sqrt(1e-6 + H**2 / 12) / math.sqrt(np.sum((k - k.mean()) ** 2) * 2)
    assert abs(1 / d.frequency - 1 / f) <= 5 * sigma_T
    assert abs(d.duty - D) <= 5 * math.sqrt(2 * (1e-6 + H**2 / 12) / n) * f


def test_window_origin_is_the_first_pwm_edge_after_a_pre_roll():
    t = np.arange(0.0, 3.0, H)
    u = np.where(t >= 0.3, _steps(t, 9.0, 0.2, phase=0.3), 0.0)
    d = detect_pwm(t, u)
    assert abs(d.phase - 0.3) <= H  # not extrapolated back into the rest
    # a record that starts exactly on an (unresolvable) edge keeps that period
    d0 = detect_pwm(t, _steps(t, 9.0, 0.2))
    assert abs(d0.phase) <= H
