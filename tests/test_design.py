"""Design optimisation: feasible, never worse than the standard capsule; Pareto; file errors."""

from __future__ import annotations

import math

import pytest

from vibrocapsule.design import optimise_design, pareto_front, read_constraints
from vibrocapsule.errors import DataFileError, ParameterError

CONSTRAINTS = """
base = "standard"
[variables]
k_2 = [10000.0, 30000.0]
G_2 = [0.6e-3, 1.4e-3]
f = [25.0, 40.0]
D = [0.2, 0.6]
P_d = [0.03, 0.09]
[limits]
max_force = 0.09
power_budget = 0.45
G_2_max = 1.4e-3
[robust]
mu = [0.15, 0.35]
samples = 4
[search]
maxiter = 3
popsize = 4
transient_periods = 20
periods = 20
"""


@pytest.fixture
def constraints(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(CONSTRAINTS)
    return read_constraints(path)


@pytest.mark.parametrize("objective,key", [("fastest", "average_velocity"),
                                           ("efficient", "efficiency"),
                                           ("robust", "robust_p05")])
def test_design_is_feasible_and_never_worse_than_the_standard_capsule(constraints, objective,
                                                                      key):
    r = optimise_design(constraints, objective, n_workers=1, progress=False)
    assert r.reference_in_search
    assert r.feasible
    point = r.design["point"]
    for name, (lo, hi) in constraints.variables.items():
        assert lo <= point[name] <= hi, name
    # the power budget, checked independently from Eq. (3)
    power = point["D"] * (point["P_d"] * r.params.R_s / r.params.k_i) ** 2 / r.params.R_s
    assert power <= 0.45 * (1 + 1e-12)
    assert point["P_d"] <= 0.09
    assert r.design[key] >= r.reference[key]
    # the parameter file content re-simulates to the reported value
    from vibrocapsule import simulate

    s = simulate(r.params, r.excitation, transient_periods=20, periods=20)
    if key != "robust_p05":
        assert getattr(s, key) == r.design[key]


def test_pareto_front_of_known_points():
    pts = [(1.0, 5.0), (2.0, 4.0), (1.5, 3.0), (3.0, 1.0), (2.0, 4.0), (0.5, 6.0)]
    idx = pareto_front(pts)
    assert [pts[i] for i in idx] == [(3.0, 1.0), (2.0, 4.0), (1.0, 5.0), (0.5, 6.0)]


def test_pareto_design_front_is_non_dominated(constraints):
    r = optimise_design(constraints, "pareto", n_workers=1, progress=False)
    assert r.front
    for a in r.front:
        assert a["feasible"] and a["average_velocity"] > 0
        for b in r.front:
            assert not (b["average_velocity"] > a["average_velocity"]
                        and b["efficiency"] > a["efficiency"])
    assert r.evaluations >= 2 * 4 * 5  # two searches, popsize * n_variables at least


@pytest.mark.parametrize("patch,match", [
    (("k_2 = [10000.0, 30000.0]", "k_9 = [1.0, 2.0]"), "not a design variable"),
    (("G_2 = [0.6e-3, 1.4e-3]", "G_2 = [0.6e-3, 2.0e-3]"), "size limit"),
    (("P_d = [0.03, 0.09]", "P_d = [0.03, 0.2]"), "max_force"),
    (("f = [25.0, 40.0]", "f = [40.0, 25.0]"), "lower < upper"),
    (("samples = 4", "samples = 1"), "samples"),
    (("power_budget = 0.45", "power_budget = -1"), "power_budget"),
])
def test_constraint_errors_name_the_key(tmp_path, patch, match):
    path = tmp_path / "c.toml"
    path.write_text(CONSTRAINTS.replace(*patch))
    with pytest.raises(ParameterError, match=match):
        read_constraints(path)


def test_unreadable_constraints(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[variables\n")
    with pytest.raises(DataFileError, match="not valid TOML"):
        read_constraints(path)
    assert math.isinf(read_constraints(_write(tmp_path, CONSTRAINTS.replace(
        "power_budget = 0.45\n", ""))).power_budget)


def _write(tmp_path, text):
    path = tmp_path / "d.toml"
    path.write_text(text)
    return path


def test_robust_mu_range_from_a_track(tmp_path):
    path = _write(tmp_path, CONSTRAINTS.replace("mu = [0.15, 0.35]", 'track = "small_bowel"'))
    c = read_constraints(path)
    from vibrocapsule.tracks import get_track

    mus = [s.mu for s in get_track("small_bowel").segments]
    assert c.robust_mu == (min(mus), max(mus))


# --------------------------------------------------------------------------- batch path
def _per_candidate(self, xs):
    """The search's evaluation before the batch path: one ``simulate`` per candidate."""
    from vibrocapsule.executor import run_tasks

    return run_tasks(self.evaluator, xs, n_workers=1, progress=False)


def test_evaluate_block_equals_one_call_per_candidate_with_spread():
    import numpy as np

    from vibrocapsule import PWMExcitation, get_preset
    from vibrocapsule.design import DesignEvaluator

    std = get_preset("standard")
    spread = ((("mu", "set", 0.15),), (("mu", "set", 0.35),), (("k_2", "scale", 1.3),),
              (("k_2", "scale", -1.0),))  # the last sample is invalid: robust -> NaN
    spread_ok = spread[:3]
    xs = [(20000.0, 1e-3, 35.0, 0.4), (-5.0, 1e-3, 35.0, 0.4),  # k_2 < 0: invalid
          (12000.0, 0.7e-3, 26.0, 0.25), (28000.0, 1.3e-3, 39.0, 0.55)]
    robust = {}
    for sp in (spread, spread_ok, ()):
        ev = DesignEvaluator(std, PWMExcitation(0.07, 35.0, 0.375), ("k_2", "G_2", "f", "D"),
                             20, 20, sp)
        block = ev.evaluate_block(xs, n_threads=2)
        single = [ev(x) for x in xs]
        np.testing.assert_array_equal(np.array(block), np.array(single))
        assert math.isnan(block[1][0]) and math.isfinite(block[0][0])
        robust[len(sp)] = block[0][2]
    assert math.isnan(robust[4]) and math.isfinite(robust[3]) and math.isnan(robust[0])


@pytest.mark.parametrize("objective", ["fastest", "robust"])
def test_search_on_the_batch_path_equals_the_per_candidate_search(constraints, objective,
                                                                   monkeypatch):
    from vibrocapsule.design import search

    batch = optimise_design(constraints, objective, n_workers=1, progress=False)
    monkeypatch.setattr(search._Mapper, "_records", _per_candidate)
    single = optimise_design(constraints, objective, n_workers=1, progress=False)
    assert batch.design == single.design
    assert batch.params == single.params and batch.excitation == single.excitation
    assert batch.evaluations == single.evaluations


@pytest.mark.slow
def test_search_on_dask_equals_the_local_search(constraints):
    distributed = pytest.importorskip("distributed")
    local = optimise_design(constraints, "robust", n_workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = optimise_design(constraints, "robust", client=client, progress=False)
    assert dask.design == local.design and dask.evaluations == local.evaluations
