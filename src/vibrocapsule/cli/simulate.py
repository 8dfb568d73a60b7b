"""``vibrocapsule simulate``: one run, summary in the paper's units or JSON in SI."""

from __future__ import annotations

import argparse
import json

from ..errors import ParameterError
from ..parameters import PWMExcitation
from ..simulation import DEFAULT_EULER_STEPS, DEFAULT_PERIODS, DEFAULT_TRANSIENT_PERIODS, simulate
from .common import (
    MM,
    add_excitation_options,
    add_model_options,
    add_window_options,
    model_from_args,
    parse_state,
)


def register(sub) -> None:
    """Add the ``simulate`` subcommand."""
    p = sub.add_parser("simulate", help="simulate one operating point",
                       description="Simulate the capsule of Eqs. (5)-(8) at one PWM setting.")
    add_model_options(p)
    add_excitation_options(p)
    add_window_options(p, transient=DEFAULT_TRANSIENT_PERIODS, periods=DEFAULT_PERIODS)
    p.add_argument("--initial", type=str, default=None, metavar="X_m,X_c,V_m,V_c",
                   help="initial state [m, m, m/s, m/s] (default rest, all zero)")
    p.add_argument("--method", choices=("exact", "euler", "scipy"), default="exact")
    p.add_argument("--steps-per-period", type=int, default=DEFAULT_EULER_STEPS,
                   help=f"Euler steps per period (default {DEFAULT_EULER_STEPS})")
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    p.add_argument("--plot", metavar="FILE.png", help="write a Fig. 7-style time history")
    p.add_argument("--panels", metavar="LIST", default=None,
                   help="comma-separated panels of --plot, top to bottom: force, acceleration, "
                        "displacement, relative, velocity, and phase (a phase portrait X_r-V_r "
                        "with the impact boundaries; default force,acceleration,displacement)")
    p.add_argument("--periods-shown", type=int, default=5, metavar="N",
                   help="periods drawn by --plot (default 5)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Handler of ``vibrocapsule simulate``."""
    if args.panels and not args.plot:
        raise ParameterError("--panels needs --plot FILE.png")
    params = model_from_args(args)
    excitation = PWMExcitation(P_d=args.amplitude, f=args.frequency, D=args.duty)
    initial = parse_state(args.initial) if args.initial else None
    result = simulate(params, excitation, transient_periods=args.transient,
                      periods=args.periods, initial_state=initial, method=args.method,
                      steps_per_period=args.steps_per_period, record_events=False)
    if args.plot:
        from ..plotting.dynamics import plot_run

        panels = [x.strip() for x in args.panels.split(",")] if args.panels else None
        plot_run(result, args.plot, panels=panels, periods_shown=args.periods_shown)
    if args.json:
        from ..analysis.periodicity import period_of_result

        out = result.to_dict()
        out["period"] = period_of_result(result)
        print(json.dumps(out))
    else:
        print(format_summary(result))
        if args.plot:
            print(f"figure written to {args.plot}")
    return 0 if result.success else 1


def format_summary(result) -> str:
    """A readable summary in the paper's units (mm/s, W, mm/J, mN)."""
    e = result.excitation
    lines = [
        f"vibrocapsule simulate ({result.method}): f = {e.f:g} Hz, P_d = {e.P_d * 1e3:.1f} mN, "
        f"D = {e.D:g}",
        f"  window           : periods {result.transient_periods} to "
        f"{result.transient_periods + result.periods} (N_0 = {result.transient_periods}, "
        f"N_a = {result.periods})",
        f"  status           : {'ok' if result.success else 'FAILED'} ({result.message})",
        f"  average velocity : {result.average_velocity * MM:.4f} mm/s   (Eq. 1)",
        f"  average power    : {result.average_power:.4f} W      (Eq. 3)",
        f"  efficiency       : {result.efficiency * MM:.4f} mm/J   (Eq. 4)",
        f"  impacts          : {result.impacts_forward} forward, "
        f"{result.impacts_backward} backward "
        f"({result.impacts_forward / result.periods:.2f} / "
        f"{result.impacts_backward / result.periods:.2f} per period)",
        f"  stuck fraction   : {result.stuck_fraction:.3f}",
        f"  energy ledger    : work {result.ledger.work_excitation * 1e3:.4f} mJ, damping "
        f"{result.ledger.damping_loss * 1e3:.4f} mJ, friction "
        f"{result.ledger.friction_loss * 1e3:.4f} mJ, residual {result.ledger.residual:.2e} J",
    ]
    return "\n".join(lines)
