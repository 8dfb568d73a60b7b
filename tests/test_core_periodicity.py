"""The compiled period test (core/periodicity.py) gives the integers of the numpy one.

Oracle: the numpy formulation of ``cycle_mismatch`` / ``detect_period`` /
``confirmed_period`` that :mod:`vibrocapsule.analysis.periodicity` used before the
kernels (copied below unchanged, as ``_np_*``). The sequences are random, periodic,
near periodic (a cycle plus noise near the tolerance), decaying flip transients
(``rho`` near -1, the case the confirmation guards against), with NaN and
infinities, and shorter than the test needs. The batch kernel over a buffer of
many histories of different lengths is compared with one call per history.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vibrocapsule.analysis.periodicity import (
    DEFAULT_CONFIRM_LAG,
    confirmed_period,
    cycle_mismatch,
    detect_period,
)
from vibrocapsule.core import periodicity as kernels
from vibrocapsule.errors import ParameterError

DRIFT_RTOL = 1e-3


# ------------------------------------------------ the numpy formulation (oracle)
def _np_cycle_mismatch(points, k, *, scales=None, repeats=3, min_checks=4):
    y = np.asarray(points, dtype=float)
    s = np.ones(y.shape[-1]) if scales is None else np.asarray(scales, dtype=float)
    m = max(repeats * k, min_checks)
    if y.shape[0] < m + k:
        return float("inf")
    tail = y[-(m + k):]
    with np.errstate(all="ignore"):
        d = np.abs(tail[k:] - tail[:-k]) / s
    if not np.all(np.isfinite(d)):
        return float("inf")
    return float(np.max(d))


def _np_detect_period(points, *, scales=None, tol=1e-6, max_period=16, repeats=3,
                      min_checks=4):
    y = np.asarray(points, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    for k in range(1, int(max_period) + 1):
        if _np_cycle_mismatch(y, k, scales=scales, repeats=repeats,
                              min_checks=min_checks) <= tol:
            return k
    return 0


def _np_confirmed_period(points, *, scales=None, tol=1e-6, max_period=16, repeats=3,
                         min_checks=4, lag=50):
    k = _np_detect_period(points, scales=scales, tol=tol, max_period=max_period,
                          repeats=repeats, min_checks=min_checks)
    if k <= 1:
        return k
    y = np.asarray(points, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    with np.errstate(all="ignore"):
        y = y / (np.ones(y.shape[-1]) if scales is None else np.asarray(scales, dtype=float))
    L = k * -(-int(lag) // k)
    n = y.shape[0]
    if n < L + 2 * k:
        return 0
    for j in [j for j in range(1, k) if k % j == 0]:
        for p in range(k):
            now = y[n - 1 - p] - y[n - 1 - p - j]
            before = y[n - 1 - p - L] - y[n - 1 - p - L - j]
            with np.errstate(all="ignore"):
                if np.max(np.abs(now - before)) > DRIFT_RTOL * np.max(np.abs(before)) + tol:
                    return 0
    return k


# ------------------------------------------------ sequences
def _cycle(rng, k, d):
    c = rng.uniform(-1.0, 1.0, size=(k, d))
    c[:, 0] += np.arange(k)  # distinct points: the minimal period is k
    return c


@st.composite
def sequences(draw):
    """``(y, scales, tol)``: one of the families of the module docstring."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kind = draw(st.sampled_from(["random", "periodic", "noisy", "flip", "nan", "short",
                                 "drift"]))
    n = draw(st.integers(0, 160))
    d = draw(st.integers(1, 4))
    k = draw(st.integers(1, 12))
    tol = draw(st.sampled_from([1e-6, 1e-4, 1e-2, 1.0]))
    scales = rng.uniform(0.2, 3.0, size=d) if draw(st.booleans()) else np.ones(d)
    if kind == "random":
        y = rng.normal(size=(n, d))
    elif kind in ("periodic", "noisy", "nan", "short"):
        y = np.tile(_cycle(rng, k, d), (n // k + 2, 1))[draw(st.integers(0, k - 1)):][:n]
        if kind == "noisy":  # noise of the size of the tolerance: either side of it
            y = y + draw(st.sampled_from([0.3, 1.0, 3.0])) * tol * rng.normal(size=y.shape)
        if kind == "nan" and n:
            y[rng.integers(0, n, size=draw(st.integers(1, 3))),
              rng.integers(0, d)] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        if kind == "short":
            y = y[:draw(st.integers(0, 3 * k + 4))]
    elif kind == "flip":  # y(n) = c + A rho^n (-1)^n with |rho| near 1: a flip transient
        rho = draw(st.sampled_from([0.9, 0.97, 0.999, 0.99999, 1.0]))
        amp = rng.uniform(-1, 1, size=d)
        steps = np.arange(n)[:, None]
        y = rng.uniform(-1, 1, size=d) + amp * (-rho) ** steps
        if draw(st.booleans()):  # on a period-2 or period-4 carrier
            y = y + np.tile(_cycle(rng, draw(st.sampled_from([2, 4])), d), (n // 2 + 4, 1))[:n]
        if n > 60 and draw(st.booleans()):  # NaN among the samples the confirmation reads
            y[n - draw(st.integers(50, 60)), rng.integers(0, d)] = np.nan
    else:  # a period-k cycle whose sub-cycle offset changes slowly
        y = np.tile(_cycle(rng, k, d), (n // k + 2, 1))[:n]
        y[:, 0] *= 1.0 + draw(st.sampled_from([1e-7, 1e-5, 1e-3])) * np.arange(n)
    return np.ascontiguousarray(y, dtype=float).reshape(-1, d), scales, tol


_OPTIONS = st.fixed_dictionaries({
    "max_period": st.integers(1, 16),
    "repeats": st.integers(0, 4),
    "min_checks": st.integers(1, 6),
    "lag": st.sampled_from([0, 1, 7, DEFAULT_CONFIRM_LAG]),
})


@settings(max_examples=400, deadline=None)
@given(seq=sequences(), options=_OPTIONS)
def test_same_periods_as_the_numpy_formulation(seq, options):
    y, scales, tol = seq
    lag = options.pop("lag")
    want_detect = _np_detect_period(y, scales=scales, tol=tol, **options)
    want_confirm = _np_confirmed_period(y, scales=scales, tol=tol, lag=lag, **options)
    assert detect_period(y, scales=scales, tol=tol, **options) == want_detect
    assert confirmed_period(y, scales=scales, tol=tol, lag=lag, **options) == want_confirm
    for k in (1, 2, 3, options["max_period"]):
        got = cycle_mismatch(y, k, scales=scales, repeats=options["repeats"],
                             min_checks=options["min_checks"])
        want = _np_cycle_mismatch(y, k, scales=scales, repeats=options["repeats"],
                                  min_checks=options["min_checks"])
        assert got == want


def test_crafted_cases_hit_every_branch():
    """Each branch of the numpy test, with the value it gives, checked on both."""
    rng = np.random.default_rng(7)
    two = np.tile(_cycle(rng, 2, 3), (60, 1))
    flip = 0.5 + 0.3 * (-0.97) ** np.arange(350)[:, None] * np.ones((1, 3))
    with_nan = two.copy()
    with_nan[0, 1] = np.nan  # only outside the detection tail: read by the drift test only
    flip_nan = flip.copy()
    flip_nan[-52, 1] = np.nan  # in both offsets "before" of the confirmation, k = 2, L = 50
    cases = {
        "flip transient, NaN where the confirmation looks: NaN never exceeds": (flip_nan, 2),
        "period 2": (two, 2),
        "flip transient, detected 2, not confirmed": (flip, 0),
        "too short to confirm": (two[:40], 0),
        "nan far back": (with_nan, 2),
        "nan in the tail": (np.r_[two, [[np.nan, 0.0, 0.0]]], 0),
        "empty": (np.zeros((0, 3)), 0),
        "constant": (np.ones((10, 3)), 1),
    }
    for name, (y, expected) in cases.items():
        assert _np_confirmed_period(y) == expected, name
        assert confirmed_period(y) == expected, name
    assert _np_detect_period(flip) == detect_period(flip) == 2
    # a zero scale: 0/0 and x/0 are not finite, so not periodic, as in numpy
    assert detect_period(two, scales=[1.0, 0.0, 1.0]) == _np_detect_period(
        two, scales=np.array([1.0, 0.0, 1.0])) == 0
    # one-dimensional samples
    assert detect_period(np.tile([0.0, 1.0, 2.0], 30)) == 3


@settings(max_examples=60, deadline=None)
@given(seqs=st.lists(sequences(), min_size=1, max_size=8), capacity=st.integers(1, 170),
       max_period=st.integers(1, 16))
def test_batch_kernel_on_a_buffer_equals_one_call_per_history(seqs, capacity, max_period):
    """Histories right-aligned in one buffer, each of its own length, some rows skipped."""
    d = seqs[0][0].shape[1]
    seqs = [(y[:, :d], s[:d], t) for y, s, t in seqs if y.shape[1] >= d]
    n_runs = len(seqs)
    history = np.full((n_runs, capacity, d), 123.0)
    lengths = np.zeros(n_runs, dtype=np.int64)
    scales = np.empty((n_runs, d))
    for i, (y, s, _) in enumerate(seqs):
        tail = y[-capacity:] if y.shape[0] else y
        history[i, capacity - tail.shape[0]:] = tail
        lengths[i] = y.shape[0]
        scales[i] = s
    rows = np.arange(0, n_runs, 2, dtype=np.int64)
    tol = seqs[0][2]
    for confirm in (False, True):
        out = np.full(n_runs, -7, dtype=np.int64)
        if confirm:
            kernels.confirmed_periods(history, lengths, rows, scales, tol, max_period, 3, 4,
                                      DEFAULT_CONFIRM_LAG, out)
        else:
            kernels.detected_periods(history, lengths, rows, scales, tol, max_period, 3, 4,
                                     out)
        for i, (y, s, _) in enumerate(seqs):
            if i % 2:
                assert out[i] == -7
                continue
            seen = y[-capacity:] if y.shape[0] else y  # what the buffer holds of it
            f = _np_confirmed_period if confirm else _np_detect_period
            assert out[i] == f(seen, scales=s, tol=tol, max_period=max_period)


def test_invalid_options_raise():
    y = np.zeros((10, 3))
    for kwargs in ({"tol": 0.0}, {"tol": np.nan}, {"max_period": 0}, {"repeats": -1},
                   {"repeats": 0, "min_checks": 0}):
        with pytest.raises(ParameterError):
            detect_period(y, **kwargs)
    with pytest.raises(ParameterError):
        confirmed_period(y, lag=-1)
    with pytest.raises(ParameterError):
        cycle_mismatch(y, 0)
    with pytest.raises(ParameterError):
        detect_period(y, scales=[1.0, 2.0])
