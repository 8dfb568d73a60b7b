"""Benchmark of parameter identification (issue 5, Section 3.2).

Identifies k_1, k_2, k_3 and c from one 10 s virtual-rig recording (Case 1 of
Table 1 at Fig. 7(b)'s excitation: P_d = 282.6 mN, f = 9 Hz, D = 0.2, so both
forward and backward impacts occur; LVDT, +/-50 g accelerometer and voltage
sampled at 1 kHz with the default sensor noise), starting from a guess 20-25 %
off. Reports wall time, CPU time, the number of simulations, and the error of
each fitted value against the truth, in units of its own standard error.

OpenBLAS threads are limited to one (before numpy loads) because the
least-squares linear algebra is small and oversubscribed threads cost more than
they save on a shared machine; pass ``--blas-threads 0`` to keep the default.
Run::

    .venv/bin/python benchmarks/bench_identify.py [--duration 10] [--seed 1] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import sys


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="recording length [s]")
    ap.add_argument("--seed", type=int, default=1, help="noise seed of the recording")
    ap.add_argument("--repeat", type=int, default=3, help="timed repetitions (best reported)")
    ap.add_argument("--blas-threads", type=int, default=1,
                    help="OpenBLAS threads (0: leave the library default)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.blas_threads > 0 and "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", str(args.blas_threads))

    import time

    from vibrocapsule import PWMExcitation, get_preset
    from vibrocapsule.experiment import record_virtual
    from vibrocapsule.identification import fit_stiffness_damping_least_squares

    truth = get_preset("case1")
    exc = PWMExcitation(P_d=0.2826, f=9.0, D=0.2)
    start = truth.replace(k_1=truth.k_1 * 1.2, k_2=truth.k_2 * 0.8, k_3=truth.k_3 * 1.25,
                          c=truth.c * 0.85)
    rec = record_virtual(truth, exc, duration=args.duration, seed=args.seed)
    names = ("k_1", "k_2", "k_3", "c")
    # warm-up (numba cache load) outside the timing
    fit_stiffness_damping_least_squares([record_virtual(truth, exc, duration=0.5, seed=0)],
                                        truth, fit=("c",), n_global=2, n_starts=1)
    best = None
    for _ in range(max(1, args.repeat)):
        wall0, cpu0 = time.perf_counter(), time.process_time()
        result = fit_stiffness_damping_least_squares([rec], start, fit=names)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        if best is None or wall < best[0]:
            best = (wall, cpu, result)
    wall, cpu, result = best
    report = {
        "recording": {"duration_s": rec.duration, "samples": rec.n_samples,
                      "sampling_rate_hz": rec.sampling_rate, "seed": args.seed},
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "simulations": result.n_simulations,
        "ms_per_simulation": 1e3 * wall / result.n_simulations,
        "residual_rms_scaled": result.residual,
        "impacts": {"forward": result.runs[0].impacts_forward,
                    "backward": result.runs[0].impacts_backward},
        "fitted": {
            n: {"value": result.values[n], "truth": getattr(truth, n),
                "start": getattr(start, n),
                "relative_error": result.values[n] / getattr(truth, n) - 1,
                "stderr": result.stderr[n],
                "error_in_stderr": (result.values[n] - getattr(truth, n)) / result.stderr[n]}
            for n in names
        },
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"identify k_1, k_2, k_3, c from one {rec.duration:g} s recording "
          f"({rec.n_samples} samples at {rec.sampling_rate:g} Hz, seed {args.seed})")
    print(f"  wall {wall:.2f} s, CPU {cpu:.2f} s, {result.n_simulations} simulations "
          f"({report['ms_per_simulation']:.2f} ms each), scaled residual RMS "
          f"{result.residual:.3f}")
    for n, row in report["fitted"].items():
        print(f"  {n:<4} start {row['start']:.5g}  fitted {row['value']:.6g}  truth "
              f"{row['truth']:.6g}  rel. error {row['relative_error']:+.2e}  "
              f"({row['error_in_stderr']:+.2f} stderr)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
