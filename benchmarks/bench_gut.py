"""Issue 13's benchmarks: transit, a Sobol' study, a design optimisation.

1. Transit of the 6 m small-bowel example (and the 6 m uniform track) on the standard
   capsule at Fig. 14's fastest point: wall time and PWM periods per second.
2. A Sobol' study of 6 parameters (examples/gut/spread.toml) with N = 1,024 base
   samples (N (d + 2) = 8,192 runs) on 2 local threads, and on a local Dask cluster of
   2 single-threaded workers (skipped when distributed is not installed).
3. A design optimisation (examples/gut/design_constraints.toml, objective fastest):
   evaluations and wall time.
4. The batch path against the per-sample path, side by side in one run: a Monte Carlo
   study (``--mc-samples`` samples of the same spread) and the Sobol' study, each
   evaluated one ``simulate`` per sample (serial, 2-process pool, Dask) and in blocks
   of ``simulate_many`` (1 thread, 2 threads, Dask); the design search per candidate
   and per generation. Every path's numbers are checked identical.

Compilation is done once before timing. Prints what it measured; asserts nothing.

Run: ``.venv/bin/python benchmarks/bench_gut.py [--base-samples N] [--mc-samples N]
[--no-dask] [--paths-only]``
"""

from __future__ import annotations

import argparse
import functools
import os
import time
from pathlib import Path

import numpy as np

from vibrocapsule import PWMExcitation, get_preset, simulate
from vibrocapsule.design import optimise_design, read_constraints
from vibrocapsule.tracks import Track, get_track, transit
from vibrocapsule.uncertainty import (
    OperatingPointModel,
    capsule_sobol_indices,
    quasi_random_samples,
    read_distributions,
    sobol_indices,
)
from vibrocapsule.uncertainty.propagation import evaluate_samples
from vibrocapsule.uncertainty.sensitivity import OUTPUTS

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "gut"
FIG14 = PWMExcitation(P_d=0.070, f=35.0, D=0.375)


def bench_transit() -> None:
    std = get_preset("standard")
    transit(std, FIG14, Track.uniform(0.001, std.mu))  # compile
    for name in ("small_bowel", "uniform"):
        t0 = time.perf_counter()
        r = transit(std, FIG14, get_track(name))
        wall = time.perf_counter() - t0
        tt = "not arrived" if r.transit_time is None else f"{r.transit_time:.1f} s"
        print(f"transit {name:<12}: {tt}, {r.periods} periods, {r.n_events} events in "
              f"{wall:.2f} s = {r.periods / wall:,.0f} periods/s, stalls {r.stalls}")


def bench_sobol(n_base: int, dask: bool) -> None:
    std = get_preset("standard")
    dists = read_distributions(EXAMPLES / "spread.toml")
    d = len(dists.names)
    simulate(std, FIG14)  # compile
    t0 = time.perf_counter()
    res = capsule_sobol_indices(std, FIG14, dists, n_base, n_workers=2, progress=False)
    wall = time.perf_counter() - t0
    runs = res["average_velocity"].runs
    print(f"sobol d={d} N={n_base}: {runs} runs on 2 local threads in {wall:.1f} s "
          f"({runs / wall:,.0f} runs/s); intervals shrinking: "
          f"{res['average_velocity'].shrinking}")
    for name, s in res["average_velocity"].indices().items():
        print(f"    {name:<4} S1 {s['first']:+.3f} +/- {s['first_conf']:.3f}   "
              f"ST {s['total']:.3f} +/- {s['total_conf']:.3f}")
    if not dask:
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        print("sobol on Dask: skipped (distributed not installed)")
        return
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: simulate(std, FIG14) and None)  # compile on the workers
        t0 = time.perf_counter()
        res_d = capsule_sobol_indices(std, FIG14, dists, n_base, client=client,
                                      progress=False)
        wall_d = time.perf_counter() - t0
    same = all((res_d["average_velocity"].first == res["average_velocity"].first).tolist())
    print(f"sobol on a local Dask cluster (2 workers): {wall_d:.1f} s "
          f"({runs / wall_d:,.0f} runs/s); indices identical to the local run's: {same}")


def bench_design() -> None:
    c = read_constraints(EXAMPLES / "design_constraints.toml")
    optimise_design(c, "fastest", n_workers=1, progress=False)  # compile (and warm)
    for workers in (1, 2):
        t0 = time.perf_counter()
        r = optimise_design(c, "fastest", n_workers=workers, progress=False)
        wall = time.perf_counter() - t0
        print(f"design fastest ({workers} worker(s)): {r.evaluations} evaluations in "
              f"{wall:.1f} s; V_avg {r.design['average_velocity'] * 1e3:.3f} mm/s vs standard "
              f"{r.reference['average_velocity'] * 1e3:.3f} mm/s")


def _per_sample(model, values):
    """The per-sample path: a function without ``evaluate_block``, one task per sample."""
    return model(values)


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _paths(label: str, runs: int, study, client, repeat: int) -> None:
    """``study(batch, n_workers, client) -> array`` on the six paths, side by side.

    Each path runs ``repeat`` times in turn (round robin, so that a change of the
    machine's load affects every path alike); its best wall time is reported.
    """
    rows = []
    for batch, workers, name in ((False, 1, "per sample, serial"),
                                 (False, 2, "per sample, 2-process pool"),
                                 (False, None, "per sample, Dask 2 workers"),
                                 (True, 1, "batch, 1 thread"),
                                 (True, 2, "batch, 2 threads"),
                                 (True, None, "batch, Dask 2 workers")):
        if workers is None and client is None:
            continue
        rows.append([name, np.inf, None, batch, workers])
    for _ in range(repeat):
        for row in rows:
            _, _, _, batch, workers = row
            out, wall = _timed(lambda b=batch, w=workers: study(b, w, client if w is None
                                                                  else None))
            row[1], row[2] = min(row[1], wall), out
    ref_wall, ref = rows[0][1], rows[0][2]
    print(f"\n{label}: {runs} runs (load average {os.getloadavg()[0]:.1f})")
    print("| path | wall [s] | runs/s | vs per sample, serial | identical |")
    print("|---|---:|---:|---:|---|")
    for name, wall, out, _, _ in rows:
        same = np.array_equal(np.asarray(out), np.asarray(ref), equal_nan=True)
        print(f"| {name} | {wall:.2f} | {runs / wall:,.0f} | {ref_wall / wall:.2f}x | "
              f"{same} |")


def bench_batch_paths(n_mc: int, n_base: int, dask: bool, repeat: int) -> None:
    std = get_preset("standard")
    dists = read_distributions(EXAMPLES / "spread.toml")
    model = OperatingPointModel(std, FIG14, dists.names)
    per_sample = functools.partial(_per_sample, model)
    points = quasi_random_samples(dists, n_mc, seed=0)
    evaluate_samples(model, points[:8], n_workers=1)  # compile both kernels' callers
    evaluate_samples(model, points[:8], n_workers=2)
    capsule_sobol_indices(std, FIG14, dists, 16, n_workers=1, progress=False)  # SALib import

    def monte_carlo(batch, workers, client):
        return evaluate_samples(model if batch else per_sample, points, n_workers=workers,
                                client=client, progress=False)

    def sobol(batch, workers, client):
        res = (capsule_sobol_indices(std, FIG14, dists, n_base, n_workers=workers,
                                     client=client, progress=False) if batch else
               sobol_indices(per_sample, dists, n_base, outputs=OUTPUTS, n_workers=workers,
                             client=client, progress=False))
        return np.concatenate([np.concatenate([r.first, r.total]) for r in res.values()])

    client = cluster = None
    if dask:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            print("Dask paths skipped (distributed not installed)")
        else:
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
            client.run(lambda: simulate(std, FIG14) and None)  # compile on the workers
            evaluate_samples(model, points[:8], client=client)
    try:
        _paths(f"Monte Carlo (propagate's evaluation, d = {len(dists.names)})", n_mc,
               monte_carlo, client, repeat)
        _paths(f"Sobol' study (capsule_sobol_indices, N = {n_base}, d = "
               f"{len(dists.names)})", n_base * (len(dists.names) + 2), sobol, client, repeat)
    finally:
        if client is not None:
            client.close()
            cluster.close()


def bench_design_paths(repeat: int) -> None:
    from vibrocapsule.design import search
    from vibrocapsule.executor import run_tasks

    def per_candidate(self, xs):
        return run_tasks(self.evaluator, xs, n_workers=self.n_workers, progress=False)

    c = read_constraints(EXAMPLES / "design_constraints.toml")
    batch_records = search._Mapper._records
    for workers in (1, 2):  # load the compiled kernels (serial and parallel) before timing
        optimise_design(c, "fastest", n_workers=workers, progress=False)
    rows = [[objective, name, None, np.inf, records, workers]
            for objective in ("fastest", "robust")
            for name, records, workers in (("per candidate, serial", per_candidate, 1),
                                           ("per candidate, 2-process pool", per_candidate, 2),
                                           ("per generation, 1 thread", batch_records, 1),
                                           ("per generation, 2 threads", batch_records, 2))]
    for _ in range(repeat):
        for row in rows:
            objective, _, _, _, records, workers = row
            search._Mapper._records = records
            try:
                r, wall = _timed(lambda o=objective, w=workers: optimise_design(
                    c, o, n_workers=w, progress=False))
            finally:
                search._Mapper._records = batch_records
            row[2], row[3] = r, min(row[3], wall)
    print(f"\ndesign search (examples/gut/design_constraints.toml; load average "
          f"{os.getloadavg()[0]:.1f})")
    print("| objective | evaluation | evaluations | wall [s] | vs per candidate, serial | "
          "same design |")
    print("|---|---|---:|---:|---:|---|")
    for objective, name, r, wall, _, _ in rows:
        ref = next(x for x in rows if x[0] == objective)
        print(f"| {objective} | {name} | {r.evaluations} | {wall:.2f} | "
              f"{ref[3] / wall:.2f}x | {r.design == ref[2].design} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base-samples", type=int, default=1024)
    ap.add_argument("--mc-samples", type=int, default=4096)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--repeat", type=int, default=2, help="best of this many (item 4)")
    ap.add_argument("--paths-only", action="store_true",
                    help="only item 4 (batch against per-sample paths)")
    args = ap.parse_args()
    if not args.paths_only:
        bench_transit()
        bench_sobol(args.base_samples, not args.no_dask)
        bench_design()
    bench_batch_paths(args.mc_samples, args.base_samples, not args.no_dask, args.repeat)
    bench_design_paths(args.repeat)


if __name__ == "__main__":
    main()
