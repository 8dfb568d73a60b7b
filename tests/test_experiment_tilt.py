"""Friction from the tilt test (Section 3.2): mu = tan(theta) and its uncertainty."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibrocapsule.errors import ParameterError
from vibrocapsule.experiment import friction_from_tilt


def test_mu_at_45_degrees_analytic():
    # tan(45 deg) = 1; d tan / d theta = sec^2 = 2; u(theta) = delta / sqrt(12)
    r = friction_from_tilt(45.0, resolution=1.0)
    delta = math.radians(1.0)
    assert r.mu == pytest.approx(1.0, rel=1e-15)
    assert r.angle_stderr == pytest.approx(delta / math.sqrt(12), rel=1e-15)
    assert r.stderr == pytest.approx(2 * delta / math.sqrt(12), rel=1e-12)
    lo, hi = r.interval
    # tan(pi/4 +/- d) = (1 +/- tan d) / (1 -/+ tan d)
    td = math.tan(delta / 2)
    assert lo == pytest.approx((1 - td) / (1 + td), rel=1e-12)
    assert hi == pytest.approx((1 + td) / (1 - td), rel=1e-12)


def test_case1_friction_from_its_angle():
    # Table 1, Case 1: mu = 0.3117 <-> theta = atan(0.3117) = 17.312 deg
    theta = math.degrees(math.atan(0.3117))
    r = friction_from_tilt(theta, resolution=0.1)
    assert r.mu == pytest.approx(0.3117, rel=1e-12)
    assert r.stderr == pytest.approx(math.radians(0.1) / math.sqrt(12) * (1 + 0.3117**2),
                                     rel=1e-12)


def test_first_order_propagation_matches_monte_carlo():
    # an independent check: uniform angle errors within +/- delta/2
    rng = np.random.default_rng(1)
    theta, delta = 30.0, 2.0
    r = friction_from_tilt(theta, resolution=delta)
    draws = np.tan(np.radians(theta + rng.uniform(-delta / 2, delta / 2, 400_000)))
    # sample std of 4e5 draws: relative standard error ~ 1/sqrt(2 n) ~ 0.1 %; the
    # second-order term of tan adds ~ (delta tan theta)^2 ~ 1e-4 relative
    assert draws.std() == pytest.approx(r.stderr, rel=5e-3)
    assert draws.min() >= r.interval[0] and draws.max() <= r.interval[1]


def test_repeated_trials_combine_resolution_and_scatter():
    angles = np.array([17.0, 17.5, 17.2, 17.4])
    r = friction_from_tilt(angles, resolution=0.5)
    mean = math.radians(angles.mean())
    var = math.radians(0.5) ** 2 / 12 + np.var(np.radians(angles), ddof=1) / angles.size
    assert r.trials == 4
    assert r.mu == pytest.approx(math.tan(mean), rel=1e-12)
    assert r.angle_stderr == pytest.approx(math.sqrt(var), rel=1e-12)
    assert r.stderr == pytest.approx(math.sqrt(var) / math.cos(mean) ** 2, rel=1e-12)


def test_radians_and_zero_resolution():
    r = friction_from_tilt(0.3, resolution=0.0, degrees=False)
    assert r.mu == pytest.approx(math.tan(0.3)) and r.stderr == 0.0
    assert r.interval == (pytest.approx(math.tan(0.3)), pytest.approx(math.tan(0.3)))


@pytest.mark.parametrize(("angle", "res"), [(0.0, 0.5), (90.0, 0.5), (-5.0, 0.5),
                                            (float("nan"), 0.5), (20.0, -1.0)])
def test_invalid_inputs(angle, res):
    with pytest.raises(ParameterError):
        friction_from_tilt(angle, resolution=res)
