"""Speed-ups of the exact kernel against their oracles: shared breakpoints, roots, cache keys."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vibrocapsule.core.closed_form import (
    MAX_ROOTS,
    damped_basis,
    derivative_coefficients,
    evaluate,
    first_crossing,
    monotone_breakpoints,
)


def test_kernel_caches_are_keyed_by_all_core_sources(tmp_path):
    """A cached kernel embeds its callees: its cache name carries a hash of every core file."""
    import shutil

    import vibrocapsule.core._jit as jit_options
    from vibrocapsule.core import exact

    if hasattr(exact.run_exact, "_cache"):  # compiled (not NUMBA_DISABLE_JIT=1)
        assert jit_options.CORE_SOURCES_HASH in exact.run_exact._cache._cache_file._index_name
    for f in (tmp_path / "a.py", tmp_path / "b.py"):
        f.write_text("x = 1\n")
    before = jit_options.core_sources_hash(tmp_path)
    (tmp_path / "b.py").write_text("x = 2\n")  # a callee's file changes ...
    assert jit_options.core_sources_hash(tmp_path) != before  # ... so every kernel's key changes
    shutil.rmtree(tmp_path)


def test_given_breakpoints_equal_the_search_of_first_crossing():
    """Breakpoints computed once on a longer interval give first_crossing's answer.

    The solver's :func:`first_crossing_and_basis` also returns the basis at the
    crossing, which must be ``damped_basis`` there.
    """
    from vibrocapsule.core.closed_form import (
        BP_C,
        BP_ROWS,
        BP_S,
        BP_T,
        first_crossing_and_basis,
    )

    sigma, q = 0.3, 9.0
    out, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    bp = np.empty((BP_ROWS, MAX_ROOTS))
    for c0, c1 in ((0.5, 0.0), (1.2, -0.1), (0.05, 0.0), (2.0, 0.0)):
        for sign in (1.0, -1.0):  # a function and its mirror share the breakpoints
            coeffs = (c0, sign * c1, 0.0, sign * 1.0, sign * -0.7)
            n = monotone_breakpoints(*coeffs, sigma, q, 0.0, 3.0, bp[BP_T], work)
            for i in range(n):
                bp[BP_C, i], bp[BP_S, i] = damped_basis(bp[BP_T, i], sigma, q)
            for hi in (1.0, 2.2, 3.0):
                cl, sl = damped_basis(0.0, sigma, q)
                ch, sh = damped_basis(hi, sigma, q)
                got, C, S = first_crossing_and_basis(*coeffs, sigma, q, 0.0, hi, 1e-12, cl, sl,
                                                     ch, sh, bp, n)
                want = first_crossing(*coeffs, sigma, q, 0.0, hi, 1e-12, out, work)
                assert got == pytest.approx(want, rel=1e-14, abs=1e-15)
                if got >= 0.0:
                    assert (C, S) == pytest.approx(damped_basis(got, sigma, q), rel=1e-12,
                                                   abs=1e-15)


_coefficient = st.one_of(st.just(0.0), st.floats(1e-3, 10.0), st.floats(-10.0, -1e-3))


@settings(max_examples=300, deadline=None)
@given(st.tuples(_coefficient, _coefficient, _coefficient, _coefficient, _coefficient),
       st.floats(0.0, 3.0), st.floats(-30.0, 60.0), st.floats(0.5, 6.0))
def test_root_from_the_basis_at_the_ends_equals_an_independent_root(coeffs, sigma, q, length):
    """Halley from the ends (with its early stop) finds brentq's root, on the violated side.

    Every monotone piece of a random ``phi`` on which it changes sign is bracketed;
    the root of :func:`bracketed_root_with_basis` must satisfy ``phi <= 0`` and agree
    with scipy's ``brentq`` (an independent bracketing method) to rounding: within a
    few ulps of ``t`` plus the width of the band where ``|phi|`` is below the rounding
    of its terms.
    """
    from scipy.optimize import brentq

    from vibrocapsule.core.closed_form import bracketed_root, bracketed_root_with_basis

    c0, c1, c2, cP, cQ = coeffs
    c1, c2 = 0.1 * c1, 0.01 * c2  # keep the polynomial part comparable to the pure part
    lo, hi = 0.0, length
    bp, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    n = monotone_breakpoints(c0, c1, c2, cP, cQ, sigma, q, lo, hi, bp, work)
    ends = [lo, *bp[:n], hi]
    for a, b in zip(ends[:-1], ends[1:], strict=True):
        fa, fb = evaluate(a, c0, c1, c2, cP, cQ, sigma, q), evaluate(b, c0, c1, c2, cP, cQ,
                                                                     sigma, q)
        if not fa * fb < 0.0:
            continue
        (Ca, Sa), (Cb, Sb) = damped_basis(a, sigma, q), damped_basis(b, sigma, q)
        got, got_C, got_S = bracketed_root_with_basis(a, b, fa, fb, Ca, Sa, Cb, Sb, c0, c1, c2,
                                                      cP, cQ, sigma, q)
        assert (got_C, got_S) == damped_basis(got, sigma, q)  # the basis at the root
        plain = bracketed_root(a, b, fa, fb, c0, c1, c2, cP, cQ, sigma, q)
        ref = brentq(lambda t: evaluate(t, c0, c1, c2, cP, cQ, sigma, q), a, b,
                     xtol=1e-30, rtol=8.9e-16, maxiter=500)
        assert a <= got <= b
        assert evaluate(got, c0, c1, c2, cP, cQ, sigma, q) <= 0.0
        eC, eS = damped_basis(ref, sigma, q)
        terms = abs(c0) + abs(c1 * ref) + abs(c2 * ref * ref) + abs(cP * eC) + abs(cQ * eS)
        d1 = evaluate(ref, *derivative_coefficients(1, c0, c1, c2, cP, cQ, sigma, q), sigma, q)
        band = 1e-14 * terms / abs(d1) if d1 != 0.0 else b - a
        for r in (got, plain):
            assert abs(r - ref) <= 4e-15 * max(abs(a), abs(b)) + band


@settings(max_examples=200, deadline=None)
@given(st.tuples(_coefficient, _coefficient, _coefficient, _coefficient, _coefficient),
       st.floats(0.0, 3.0), st.floats(-30.0, 60.0), st.floats(0.5, 6.0))
def test_breakpoints_with_basis_equal_the_plain_search(coeffs, sigma, q, length):
    """Given the basis at the ends, the breakpoints and their basis are those of the search."""
    from vibrocapsule.core.closed_form import monotone_breakpoints_with_basis

    c0, c1, c2, cP, cQ = coeffs
    coeffs = (c0, 0.1 * c1, 0.01 * c2, cP, cQ)
    bp, work = np.empty(MAX_ROOTS), np.empty(MAX_ROOTS)
    n = monotone_breakpoints(*coeffs, sigma, q, 0.0, length, bp, work)
    from vibrocapsule.core.closed_form import BP_C, BP_ROWS, BP_S, BP_T

    buf = np.empty((BP_ROWS, MAX_ROOTS))
    cl, sl = damped_basis(0.0, sigma, q)
    ch, sh = damped_basis(length, sigma, q)
    m = monotone_breakpoints_with_basis(*coeffs, sigma, q, 0.0, length, cl, sl, ch, sh, buf)
    got, C, S = buf[BP_T], buf[BP_C], buf[BP_S]
    assert m == n
    np.testing.assert_allclose(got[:m], bp[:n], rtol=1e-12, atol=1e-14)
    for i in range(m):  # the basis there (at the exact zero of a pure part: to rounding)
        want = damped_basis(got[i], sigma, q)
        assert C[i] == pytest.approx(want[0], rel=1e-9, abs=1e-12)
        assert S[i] == pytest.approx(want[1], rel=1e-9, abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(_coefficient, _coefficient, st.floats(0.0, 5.0), st.floats(0.1, 400.0),
       st.floats(0.0, 10.0), st.floats(0.01, 10.0))
def test_zero_progression_from_the_phase_equals_pure_zeros(P, Q, sigma, q, lo, length):
    """The cached phase gives pure_zeros' zeros on any later interval, and the basis there."""
    from vibrocapsule.core.closed_form import (
        BP_C,
        BP_ROWS,
        BP_S,
        BP_T,
        pure_phase,
        pure_zeros,
        pure_zeros_from_phase,
    )

    if P == 0.0 and Q == 0.0:
        return
    hi = lo + length
    want = np.empty(MAX_ROOTS)
    n = pure_zeros(P, Q, sigma, q, lo, hi, want)
    w = math.sqrt(q)
    phase = pure_phase(P, Q, 1.0 / w)
    buf = np.empty((BP_ROWS, MAX_ROOTS))
    m = pure_zeros_from_phase(*phase, w, 1.0 / w, sigma, lo, hi, buf)
    # a zero within rounding of an end may be counted on either side of it
    inner = [t for t in want[:n] if lo + 1e-12 * hi < t < hi - 1e-12 * hi]
    got = buf[BP_T, :m]
    assert len(inner) <= m <= n + 1
    for t in inner:
        assert np.min(np.abs(got - t)) <= 1e-13 * max(t, 1.0)
    for i in range(m):
        C, S = damped_basis(got[i], sigma, q)
        assert buf[BP_C, i] == pytest.approx(C, rel=1e-9, abs=1e-12)
        assert buf[BP_S, i] == pytest.approx(S, rel=1e-9, abs=1e-12)
        assert abs(P * buf[BP_C, i] + Q * buf[BP_S, i]) <= 1e-12 * (abs(P) + abs(Q) / w)


def test_subnormal_forcing_is_a_scaled_copy_of_normal_forcing():
    """Found by hypothesis on a fresh clone: with a subnormal P_d the amplitudes of the pure
    parts are subnormal, 1/R overflowed in the zero progression and the state became NaN.

    Oracle: with mu = 0 and both gaps zero the model is positively homogeneous in P_d
    (every force is linear, every surface at X_r = 0), so the motion at P_d = 2.2e-309 is
    the motion at P_d = 1e-3 scaled: the same events at the same times.
    """
    from vibrocapsule import CapsuleParameters, PWMExcitation, simulate

    p = CapsuleParameters(M_c=0.125, M_m=0.03125, mu=0.0, G_1=0.0, G_2=0.0, G_3=0.0, k_1=0.0,
                          k_2=10.0, k_3=0.0, c=0.0, k_i=0.0625, R_s=1.0)
    runs = [simulate(p, PWMExcitation(P_d=P_d, f=1.0, D=0.75), transient_periods=0,
                     periods=4) for P_d in (2.225073858507203e-309, 1e-3)]
    tiny, normal = runs
    assert tiny.success and normal.success
    assert list(tiny.events.kind) == list(normal.events.kind)
    np.testing.assert_allclose(tiny.events.time, normal.events.time, rtol=1e-9, atol=1e-12)


def test_pure_phase_at_tiny_and_huge_amplitudes():
    """``sin(theta)`` and ``cos(theta)`` of the zero progression stay on the unit circle."""
    from vibrocapsule.core.closed_form import pure_phase

    w = 3.0
    for scale in (1e-310, 1e-200, 1.0, 1e200, 1e300):
        theta, s, c_over_w = pure_phase(0.6 * scale, -0.8 * scale * w, 1.0 / w)
        c = c_over_w * w
        assert np.isfinite([theta, s, c]).all()
        assert abs(s * s + c * c - 1.0) < 1e-12, scale
        assert abs(theta - np.arctan2(-0.8, 0.6)) < 1e-12
