"""The closed-form building blocks of the exact solver against independent oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from vibrocapsule.core.closed_form import (
    MAX_ROOTS,
    damped_basis,
    derivative_coefficients,
    evaluate,
    first_crossing,
    monotone_breakpoints,
    pure_zeros,
)


@pytest.mark.parametrize(("sigma", "w2"), [(0.5, 4.0), (3.0, 4.0), (2.0, 4.0), (1.0, 0.0),
                                           (0.0, 9.0), (0.0, 0.0)])
def test_homogeneous_solution_matches_matrix_exponential(sigma, w2):
    """e^{-st}(y0 C + (v0 + s y0) S) solves y'' + 2 s y' + w2 y = 0 (oracle: expm)."""
    q = w2 - sigma * sigma
    y0, v0 = 0.7, -1.3
    A = np.array([[0.0, 1.0], [-w2, -2.0 * sigma]])
    for t in (0.0, 0.1, 0.77, 2.5):
        eC, eS = damped_basis(t, sigma, q)
        y = y0 * eC + (v0 + sigma * y0) * eS
        ref = expm(A * t) @ np.array([y0, v0])
        assert y == pytest.approx(ref[0], rel=1e-12, abs=1e-14)


def test_basis_does_not_overflow_when_overdamped():
    eC, eS = damped_basis(50.0, 30.0, 1.0 - 30.0**2)
    assert math.isfinite(eC) and math.isfinite(eS)
    lam = math.sqrt(30.0**2 - 1.0)
    assert eC == pytest.approx(0.5 * math.exp((lam - 30.0) * 50.0), rel=1e-9)


def test_derivative_matches_finite_difference():
    coeffs = (0.3, -0.2, 0.05, 1.1, -0.4)
    sigma, q = 0.7, 5.0
    d = derivative_coefficients(1, *coeffs, sigma, q)
    for t in (0.2, 1.0, 3.3):
        h = 1e-6
        fd = (evaluate(t + h, *coeffs, sigma, q) - evaluate(t - h, *coeffs, sigma, q)) / (2 * h)
        assert evaluate(t, *d, sigma, q) == pytest.approx(fd, rel=1e-7)


@pytest.mark.parametrize(("sigma", "q"), [(0.3, 16.0), (2.0, -1.5), (1.0, 0.0)])
def test_pure_zeros_match_dense_sign_changes(sigma, q):
    P, Q = 0.8, 2.5
    out = np.empty(MAX_ROOTS)
    n = pure_zeros(P, Q, sigma, q, 0.0, 3.0, out)
    t = np.linspace(0.0, 3.0, 300001)
    vals = np.array([evaluate(x, 0.0, 0.0, 0.0, P, Q, sigma, q) for x in t])
    changes = t[1:][np.sign(vals[1:]) != np.sign(vals[:-1])]
    assert n == len(changes)
    assert np.allclose(out[:n], changes, atol=2e-5)


def test_breakpoints_are_zeros_of_the_derivative():
    coeffs = (0.1, -0.5, 0.2, 1.0, 3.0)
    sigma, q = 0.2, 30.0
    out, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    n = monotone_breakpoints(*coeffs, sigma, q, 0.0, 0.5, out, work)
    d = derivative_coefficients(1, *coeffs, sigma, q)
    assert n >= 1
    for t in out[:n]:
        assert abs(evaluate(t, *d, sigma, q)) < 1e-10


def test_grazing_crossing_is_found_where_sampling_misses_it():
    """phi = 1e-9 + e^{-st}(cos wt ...) dips below zero for ~1e-5 s only."""
    sigma, q = 0.0, 1.0  # phi(t) = a0 + cos(t)
    a0 = 1.0 - 1e-10  # min of phi = -1e-10 at t = pi
    out, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    t_cross = first_crossing(a0, 0.0, 0.0, 1.0, 0.0, sigma, q, 0.0, 3.7, 0.0, out, work)
    # exact: cos(t) = -a0 -> t = pi - acos(a0)
    assert t_cross == pytest.approx(math.pi - math.acos(a0), abs=1e-9)
    coarse = np.linspace(0.0, 3.7, 1001)
    assert np.all(a0 + np.cos(coarse) > 0.0)  # a fine sampling misses it


def test_touching_zero_is_not_a_crossing():
    out, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    # phi = 1 + cos t touches 0 at pi without going below
    r = first_crossing(1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 4.0, 0.0, out, work)
    assert r == -1.0


def test_start_on_surface_moving_inward_is_not_an_event():
    out, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    # phi = sin t: starts at 0 and increases, crosses below zero at pi
    r = first_crossing(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 4.0, 1e-12, out, work)
    assert r == pytest.approx(math.pi, rel=1e-14)


def test_start_on_surface_moving_outward_is_immediate():
    out, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    r = first_crossing(0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 1e-12, out, work)
    assert r == 0.0


@pytest.mark.parametrize(("sigma", "q", "tau"), [(17.0, 2.6e3, 0.05), (78.0, 8.8e6, 0.3),
                                                 (40.0, -900.0, 0.2), (5.0, 0.1, 1.0),
                                                 (60.0, 1e-4, 2.0)])
def test_damping_integral_closed_form_matches_quadrature(sigma, q, tau):
    """c int V_r^2 dt in closed form vs composite Gauss-Legendre (and vs scipy.quad)."""
    from scipy.integrate import quad

    from vibrocapsule.core.closed_form import pure_derivative
    from vibrocapsule.core.exact import damping_integral, damping_integral_quadrature

    P, Q = 1.3e-3, -0.4
    Pv, Qv = pure_derivative(P, Q, sigma, q)
    closed = damping_integral(tau, 0.5, sigma, q, 2e-3, 0.0, 0.0, P, Q, Pv, Qv)
    gl = damping_integral_quadrature(tau, 0.5, sigma, q, 2e-3, 0.0, 0.0, P, Q, Pv, Qv)

    def v2(t):
        return evaluate(t, 0.0, 0.0, 0.0, Pv, Qv, sigma, q) ** 2

    ref, _ = quad(v2, 0.0, tau, limit=2000, epsabs=0.0, epsrel=1e-13)
    assert closed == pytest.approx(gl, rel=1e-11)
    assert closed == pytest.approx(0.5 * ref, rel=1e-9)


def _assert_damping_integral_matches_quad(sigma, q, tau):
    """damping_integral of V_r = beta + pure(Pv, Qv) against scipy.quad of V_r^2 (1e-12)."""
    from scipy.integrate import quad

    from vibrocapsule.core.closed_form import pure_derivative
    from vibrocapsule.core.exact import damping_integral

    P, Q = 1.3e-3, -0.4
    Pv, Qv = pure_derivative(P, Q, sigma, q)
    beta = 2e-3
    got = damping_integral(tau, 0.5, sigma, q, 0.0, beta, 0.0, P, Q, Pv, Qv)

    def v2(t):
        return (beta + evaluate(t, 0.0, 0.0, 0.0, Pv, Qv, sigma, q)) ** 2

    ref, _ = quad(v2, 0.0, tau, epsabs=0.0, epsrel=1e-13)
    assert got == pytest.approx(0.5 * ref, rel=1e-12)


@pytest.mark.parametrize(("sigma", "q", "tau"), [(20.6, 1.2e6, 4e-4), (17.0, 2.6e3, 1e-6),
                                                 (40.0, -900.0, 5e-3), (5.0, 0.0, 1e-2)])
def test_damping_integral_of_short_segments_matches_quad(sigma, q, tau):
    """Short segments use the Taylor series of V_r (oracle: scipy.quad of V_r^2)."""
    from vibrocapsule.core.exact import TAYLOR_RADIUS

    assert (sigma + math.sqrt(abs(q))) * tau <= TAYLOR_RADIUS  # the Taylor branch is taken
    _assert_damping_integral_matches_quad(sigma, q, tau)


def test_bracketed_root_is_on_the_violated_side_and_tight():
    """The root of cos(t) - 0.3 on [0, 2] (oracle: acos), returned where phi <= 0."""
    from vibrocapsule.core.closed_form import bracketed_root

    a, b = 0.0, 2.0
    fa, fb = evaluate(a, -0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0), evaluate(b, -0.3, 0.0, 0.0, 1.0,
                                                                       0.0, 0.0, 1.0)
    r = bracketed_root(a, b, fa, fb, -0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
    assert r == pytest.approx(math.acos(0.3), rel=1e-15)
    assert evaluate(r, -0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0) <= 0.0


def test_bracketed_root_converges_across_a_flat_stretch():
    # phi' of a sliding capsule with k_1 = 0 (w2 = 0, so the basis tends to a constant):
    # it falls from +17 to -2.45 within 0.05 s, then stays flat. Halley steps on the flat
    # part are tiny; the root must still be found (found by hypothesis, see
    # test_exact_solver.test_sliding_without_spring_starts_without_zeno).
    from vibrocapsule.core.closed_form import bracketed_root, evaluate

    c = (-2.4525, 0.0, 0.0, 19.698333333333334, -1050.5777777777778)
    sigma, q = 53.333333333333336, -2844.444444444445
    fl, fr = evaluate(0.0, *c, sigma, q), evaluate(0.5, *c, sigma, q)
    root = bracketed_root(0.0, 0.5, fl, fr, *c, sigma, q)
    assert abs(evaluate(root, *c, sigma, q)) < 1e-12
    assert 0.0195 < root < 0.0196


@pytest.mark.parametrize(("sigma", "q", "tau"), [(17.4, 2.33e3, 9.5e-3), (40.0, 100.0, 1.8e-2),
                                                 (30.0, 0.0, 2.5e-2), (60.0, -400.0, 1.2e-2)])
def test_damping_integral_near_critical_damping_matches_quad(sigma, q, tau):
    """Where the closed form cancels (sqrt|q| tau < 0.5) the Taylor series replaces
    Gauss-Legendre up to (sigma + sqrt|q|) tau <= 1 (oracle: scipy.quad of V_r^2)."""
    from vibrocapsule.core.exact import TAYLOR_RADIUS, TAYLOR_RADIUS_MAX

    rq = math.sqrt(abs(q))
    assert rq * tau < 0.5 and TAYLOR_RADIUS < (sigma + rq) * tau <= TAYLOR_RADIUS_MAX
    _assert_damping_integral_matches_quad(sigma, q, tau)
