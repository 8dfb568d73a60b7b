"""Exact vs Euler vs scipy, side by side in one run (issue 2's benchmark).

For Case 1 (f = 16 Hz, P_d = 183.3 mN, D = 0.5) and the standard capsule
(f = 35 Hz, P_d = 70 mN, D = 0.375), 1,000 simulated periods each (N_0 = 100,
N_a = 900): wall time per simulated period and |V_avg - V_exact| for the exact
solver, Euler at T/10^4, T/10^5, T/10^6 and the scipy reference. Prints ratios
measured in this run; no absolute timing is asserted anywhere.

Run: ``.venv/bin/python benchmarks/bench_solvers.py [--scipy-periods N]``
"""

from __future__ import annotations

import argparse
import time

from vibrocapsule import PWMExcitation, get_preset, simulate

CASES = [
    ("case1", PWMExcitation(P_d=0.1833, f=16.0, D=0.5)),
    ("standard", PWMExcitation(P_d=0.07, f=35.0, D=0.375)),
]
N0, NA = 100, 900


def timed(fn, repeat):
    best = float("inf")
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scipy-periods", type=int, default=N0 + NA,
                    help="simulated periods for scipy (default all 1000; fewer is faster)")
    args = ap.parse_args()
    n_total = N0 + NA
    for name, exc in CASES:
        p = get_preset(name)
        simulate(p, exc, transient_periods=1, periods=1)  # compile / load cache
        simulate(p, exc, transient_periods=1, periods=1, method="euler", steps_per_period=100)
        rows = []
        t_ex, ex = timed(lambda p=p, exc=exc: simulate(p, exc, transient_periods=N0, periods=NA,
                                                         record_events=False), 5)
        rows.append(("exact", t_ex / n_total, 0.0, ex))
        for steps in (10**4, 10**5, 10**6):
            t, r = timed(lambda p=p, exc=exc, steps=steps: simulate(
                p, exc, transient_periods=N0, periods=NA, method="euler",
                steps_per_period=steps), 1 if steps >= 10**6 else 2)
            rows.append((f"euler T/1e{len(str(steps)) - 1}", t / n_total,
                         abs(r.average_velocity - ex.average_velocity), r))
        sp_periods = min(args.scipy_periods, n_total)
        n0_sp = min(N0, sp_periods - 1)
        ex_sp = ex if sp_periods == n_total else simulate(
            p, exc, transient_periods=n0_sp, periods=sp_periods - n0_sp, record_events=False)
        t_sp, sp = timed(lambda p=p, exc=exc, n0=n0_sp, n=sp_periods: simulate(
            p, exc, transient_periods=n0, periods=n - n0, method="scipy"), 1)
        rows.append((f"scipy ({sp_periods} periods)", t_sp / sp_periods,
                     abs(sp.average_velocity - ex_sp.average_velocity), sp))
        print(f"\n{name}: f = {exc.f:g} Hz, P_d = {exc.P_d * 1e3:.1f} mN, D = {exc.D:g}; "
              f"V_exact = {ex.average_velocity * 1e3:.9f} mm/s, {ex.n_events} events")
        print(f"{'method':24s} {'s/period':>12s} {'x slower than exact':>20s} "
              f"{'|V - V_exact| [m/s]':>20s} {'relative':>10s}")
        for label, per, err, _ in rows:
            rel = err / abs(ex.average_velocity) if ex.average_velocity else float("nan")
            print(f"{label:24s} {per:12.3e} {per / rows[0][1]:20.1f} {err:20.3e} {rel:10.2e}")


if __name__ == "__main__":
    main()
