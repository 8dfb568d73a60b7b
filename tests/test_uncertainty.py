"""Uncertainty propagation: vanishing spread -> deterministic value; Ishigami Sobol indices."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibrocapsule import PWMExcitation, get_preset, simulate
from vibrocapsule.errors import DataFileError, ParameterError
from vibrocapsule.uncertainty import (
    Distribution,
    DistributionSet,
    distributions_from_identify,
    ishigami,
    ishigami_indices,
    propagate,
    quasi_random_samples,
    read_distributions,
    sobol_indices,
)

STANDARD = get_preset("standard")
#: Fig. 14's fastest forward point of the standard capsule (Section 4.4).
FIG14_FASTEST = PWMExcitation(P_d=0.070, f=35.0, D=0.375)
WINDOW = {"transient_periods": 20, "periods": 20}
PI = math.pi


def _normal_set(rel: float) -> DistributionSet:
    return DistributionSet(tuple(
        Distribution(n, "normal", mean=getattr(STANDARD, n), std=rel * getattr(STANDARD, n))
        for n in ("k_2", "c", "mu")))


def test_monte_carlo_mean_converges_to_the_deterministic_value_for_vanishing_spread():
    det = simulate(STANDARD, FIG14_FASTEST, **WINDOW).average_velocity
    errors = []
    for rel in (1e-2, 1e-4, 1e-6):
        r = propagate(STANDARD, FIG14_FASTEST, _normal_set(rel), 16, n_workers=1,
                      progress=False, **WINDOW)
        assert r.failed == 0
        errors.append(abs(r.to_dict()["average_velocity"]["mean"] - det))
    # the error of the mean falls with the spread (first order: 100x per step, allow 10x)
    assert errors[1] < errors[0] / 10
    assert errors[2] < errors[1] / 10
    assert errors[2] < 1e-6 * abs(det)


def test_zero_spread_is_exactly_deterministic():
    det = simulate(STANDARD, FIG14_FASTEST, **WINDOW)
    r = propagate(STANDARD, FIG14_FASTEST, _normal_set(0.0), 4, n_workers=1, progress=False,
                  **WINDOW)
    assert np.all(r.average_velocity == det.average_velocity)
    assert np.all(r.efficiency == det.efficiency)
    assert r.probability_forward == 1.0


def test_out_of_range_draws_are_counted_as_failed_not_raised():
    d = DistributionSet((Distribution("mu", "normal", mean=0.01, std=0.5),))
    r = propagate(STANDARD, FIG14_FASTEST, d, 32, n_workers=1, progress=False, **WINDOW)
    assert 0 < r.failed < 32
    assert np.all(np.isnan(r.average_velocity[r.samples[:, 0] < 0]))


def test_quasi_random_marginals_and_copula_correlation():
    d = DistributionSet((Distribution("k_2", "normal", mean=1.0, std=2.0),
                         Distribution("c", "lognormal", mean=0.3, std=0.03),
                         Distribution("mu", "uniform", lower=0.1, upper=0.3)),
                        correlation=np.array([[1, 0.8, 0], [0.8, 1, 0], [0, 0, 1.0]]))
    x = quasi_random_samples(d, 4096, seed=1)
    assert x[:, 0].mean() == pytest.approx(1.0, abs=0.01)
    assert x[:, 0].std() == pytest.approx(2.0, rel=0.01)
    assert x[:, 1].mean() == pytest.approx(0.3, rel=1e-3)
    assert x[:, 1].std() == pytest.approx(0.03, rel=0.02)
    assert x[:, 2].min() >= 0.1 and x[:, 2].max() <= 0.3
    z = np.log(x[:, 1])
    assert np.corrcoef(x[:, 0], z)[0, 1] == pytest.approx(0.8, abs=0.02)
    assert abs(np.corrcoef(x[:, 0], x[:, 2])[0, 1]) < 0.03


def test_ishigami_indices_through_the_same_path():
    """Sobol' indices of the Ishigami function through SALib and run_tasks (Saltelli 2010)."""
    box = tuple(Distribution(n, "uniform", lower=-PI, upper=PI) for n in ("x1", "x2", "x3"))
    res = sobol_indices(ishigami, DistributionSet(box), 1024, n_workers=1,
                        progress=False)["output"]
    exact = ishigami_indices()
    for j, name in enumerate(("x1", "x2", "x3")):
        first, total = exact[name]
        # within the bootstrap interval (plus a little: 95 % intervals miss 1 in 20)
        assert abs(res.first[j] - first) <= 1.5 * res.first_conf[j] + 0.01, name
        assert abs(res.total[j] - total) <= 1.5 * res.total_conf[j] + 0.01, name
    assert res.runs == 1024 * 5
    assert [s["base_samples"] for s in res.ladder] == [256, 512, 1024]
    assert res.shrinking


def test_ishigami_pool_equals_serial():
    box = DistributionSet(tuple(Distribution(n, "uniform", lower=-PI, upper=PI)
                                for n in ("x1", "x2", "x3")))
    a = sobol_indices(ishigami, box, 16, n_workers=1, progress=False)["output"]
    b = sobol_indices(ishigami, box, 16, n_workers=2, progress=False)["output"]
    assert np.array_equal(a.first, b.first) and np.array_equal(a.total, b.total)
    # the bootstrap intervals are reproducible as well (seeded, also for seed 0)
    assert np.array_equal(a.first_conf, b.first_conf)
    assert np.array_equal(a.total_conf, b.total_conf)


def test_sobol_refuses_correlated_inputs_and_bad_sizes():
    d = DistributionSet((Distribution("k_2", "normal", mean=1.0, std=0.1),
                         Distribution("c", "normal", mean=1.0, std=0.1)),
                        correlation=np.array([[1, 0.5], [0.5, 1.0]]))
    with pytest.raises(ParameterError, match="independent"):
        sobol_indices(ishigami, d, 16, n_workers=1)
    with pytest.raises(ParameterError, match="power of two"):
        sobol_indices(ishigami, DistributionSet(d.distributions), 100, n_workers=1)


def test_distribution_files(tmp_path):
    good = tmp_path / "d.toml"
    good.write_text('[k_2]\ndistribution = "normal"\nmean = 18800.0\nstd = 900.0\n'
                    '[mu]\ndistribution = "uniform"\nlower = 0.15\nupper = 0.35\n'
                    '[correlation]\nnames = ["k_2", "mu"]\nmatrix = [[1.0, 0.3], [0.3, 1.0]]\n')
    d = read_distributions(good)
    assert d.names == ("k_2", "mu")
    assert d.correlation[0, 1] == 0.3
    bad = tmp_path / "b.toml"
    bad.write_text('[k_9]\ndistribution = "normal"\nmean = 1.0\nstd = 1.0\n')
    with pytest.raises(ParameterError, match="k_9"):
        read_distributions(bad)
    bad.write_text('[k_2]\ndistribution = "normal"\nmean = 1.0\n')
    with pytest.raises(ParameterError, match="missing std"):
        read_distributions(bad)
    bad.write_text('[k_2]\ndistribution = "gamma"\nmean = 1.0\n')
    with pytest.raises(ParameterError, match="one of normal"):
        read_distributions(bad)
    bad.write_text('[mu]\ndistribution = "uniform"\nlower = 0.3\nupper = 0.1\n')
    with pytest.raises(ParameterError, match="lower"):
        read_distributions(bad)
    bad.write_text("[mu\n")
    with pytest.raises(DataFileError, match="not valid TOML"):
        read_distributions(bad)
    ident = tmp_path / "fit.json"
    ident.write_text('{"fitted": {"k_2": {"value": 18000.0, "stderr": 120.0, "spread": 0}}}')
    d = distributions_from_identify(ident)
    assert d.distributions[0].mean == 18000.0 and d.distributions[0].std == 120.0
    ident.write_text('{"M_c": 1}')
    with pytest.raises(DataFileError, match="fitted"):
        distributions_from_identify(ident)


def test_monte_carlo_resumes_from_its_checkpoint(tmp_path):
    from vibrocapsule.executor import read_checkpoint

    ckpt = tmp_path / "mc.ckpt"
    d = _normal_set(1e-2)
    a = propagate(STANDARD, FIG14_FASTEST, d, 8, n_workers=1, progress=False,
                  checkpoint=ckpt, chunk_size=4, **WINDOW)
    header, done = read_checkpoint(ckpt)
    assert header["n_tasks"] == 2 and len(done) == 2  # two blocks of 4 samples
    b = propagate(STANDARD, FIG14_FASTEST, d, 8, n_workers=1, progress=False,
                  checkpoint=ckpt, chunk_size=4, **WINDOW)  # read back, nothing rerun
    assert np.array_equal(a.average_velocity, b.average_velocity)


def test_velocity_bands_with_zero_spread_are_the_deterministic_curve():
    from vibrocapsule.uncertainty import velocity_bands

    freqs = [20.0, 30.0, 35.0]
    bands = velocity_bands(STANDARD, FIG14_FASTEST, _normal_set(0.0), freqs, 4, n_workers=1,
                           progress=False, **WINDOW)
    stats = bands.statistics()
    for j, f in enumerate(freqs):
        det = simulate(STANDARD, FIG14_FASTEST.replace(f=f), **WINDOW).average_velocity
        assert stats["p05"][j] == det and stats["p95"][j] == det
    ds = bands.to_dataset()
    assert ds["velocity"].shape == (4, 3)


def test_optimum_spread_with_zero_spread_is_optimise():
    from vibrocapsule.studies.optimise import optimise
    from vibrocapsule.uncertainty import optimum_spread

    box = {"f": (32.0, 38.0), "D": (0.3, 0.45)}
    steps = {"f": 2.0, "D": 0.05}
    stats = optimum_spread(STANDARD, FIG14_FASTEST, _normal_set(0.0), 2, bounds=box,
                           grid_steps=steps, n_workers=1, progress=False, **WINDOW)
    ref = optimise(STANDARD, FIG14_FASTEST, bounds=box, grid_steps=steps, n_workers=1,
                   progress=False, **WINDOW).to_dict()
    for name in ("fastest_forward", "most_efficient_forward"):
        assert stats[name]["frequency"]["mean"] == ref[name]["frequency"]
        assert stats[name]["average_velocity"]["std"] == 0.0
