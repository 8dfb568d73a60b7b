"""``vibrocapsule process | record | identify``: the bench side of the model (Sections 2-3.2).

* ``process FILES...``: Eqs. (1)-(4) on recordings, one row per run.
* ``record --out FILE``: a synthetic recording from the virtual rig.
* ``identify RECORDINGS... --params BASE --fit k_1,k_2,k_3,c --out FITTED.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import DataFileError, ParameterError
from ..io.parameter_files import write_parameters
from ..io.recordings import FORMATS, read_recording, write_recording
from ..parameters import PWMExcitation
from .common import MM, add_excitation_options, add_model_options, model_from_args


def _pairs(items: list[str] | None, option: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(f"{option} expects CHANNEL=VALUE; got {item!r}")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def _add_read_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--column", action="append", metavar="CHANNEL=NAME",
                   help="column/channel holding a canonical channel (time, displacement, "
                        "acceleration, voltage); repeatable")
    p.add_argument("--unit", action="append", metavar="CHANNEL=UNIT",
                   help="unit of a channel in the file (e.g. displacement=mm, "
                        "acceleration=g, voltage=mV, time=ms); repeatable")


def _read_options(args) -> dict:
    return {"columns": _pairs(args.column, "--column"), "units": _pairs(args.unit, "--unit")}


def register(sub) -> None:
    """Add the ``process``, ``record`` and ``identify`` subcommands."""
    p = sub.add_parser("process", help="Eqs. (1)-(4) on recordings",
                       description="Average velocity, excitation amplitude, power and "
                                   "efficiency (Eqs. (1)-(4)) of recorded runs; f and D from "
                                   "the voltage's PWM edges.")
    p.add_argument("files", nargs="+", metavar="FILE", help=f"recordings ({', '.join(FORMATS)})")
    add_model_options(p)
    p.add_argument("--transient", type=int, default=0, metavar="N_0",
                   help="whole periods skipped after the first PWM period start (default 0)")
    p.add_argument("--periods", type=int, default=None, metavar="N_a",
                   help="periods averaged (default: all whole periods left)")
    p.add_argument("--frequency", type=float, default=None, metavar="f",
                   help="PWM frequency [Hz] (default: detected)")
    p.add_argument("--duty", type=float, default=None, metavar="D",
                   help="duty cycle ratio (default: detected)")
    _add_read_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    p.add_argument("--out", metavar="TABLE.csv|TABLE.nc",
                   help="write the table as CSV or NetCDF (xarray)")
    p.set_defaults(handler=run_process)

    r = sub.add_parser("record", help="synthetic recording from the virtual rig",
                       description="Simulate the model and sample it through the rig's sensors "
                                   "(LVDT, +/-50 g accelerometer, voltage; 1 kHz).")
    add_model_options(r)
    add_excitation_options(r)
    length = r.add_mutually_exclusive_group()
    length.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                        help="recording length [s] (default 10)")
    length.add_argument("--periods", type=int, default=None, metavar="N",
                        help="recording length in PWM periods")
    r.add_argument("--seed", type=int, default=None, help="noise seed (default: random)")
    r.add_argument("--sampling-rate", type=float, default=1000.0, metavar="HZ",
                   help="DAQ sampling rate [Hz] (default 1000)")
    r.add_argument("--lvdt-noise", type=float, default=None, metavar="M",
                   help="LVDT noise standard deviation [m] (default 5e-6)")
    r.add_argument("--accel-noise", type=float, default=None, metavar="M/S2",
                   help="accelerometer noise standard deviation [m/s^2] (default 0.02 g)")
    r.add_argument("--voltage-noise", type=float, default=None, metavar="V",
                   help="voltage noise standard deviation [V] (default 5e-3)")
    r.add_argument("--rise-time", type=float, default=None, metavar="S",
                   help="voltage edge rise time [s] (default 2e-4)")
    r.add_argument("--no-accelerometer", action="store_true",
                   help="record no acceleration (Case 3)")
    r.add_argument("--out", required=True, metavar="FILE",
                   help=f"output recording ({', '.join(FORMATS)})")
    r.set_defaults(handler=run_record)

    i = sub.add_parser("identify", help="fit k_1, k_2, k_3, c to recordings (Section 3.2)",
                       description="Match simulated to recorded displacement and acceleration "
                                   "for each run, then average over runs (Section 3.2).")
    i.add_argument("files", nargs="+", metavar="RECORDING")
    add_model_options(i)
    i.add_argument("--fit", default="k_1,k_2,k_3,c", metavar="NAMES",
                   help="comma-separated parameters to fit (k_1,k_2,k_3,c,mu,P_d; "
                        "default k_1,k_2,k_3,c)")
    i.add_argument("--transient", type=int, default=0, metavar="N_0",
                   help="periods left out of the residuals (default 0)")
    i.add_argument("--bound-factor", type=float, default=4.0,
                   help="search box [p/F, p F] around the base values (default 4)")
    i.add_argument("--starts", type=int, default=3, help="local starts (default 3)")
    i.add_argument("--global-points", type=int, default=32,
                   help="Sobol points of the global stage (default 32)")
    i.add_argument("--no-acceleration", action="store_true",
                   help="fit the displacement only")
    i.add_argument("--seed", type=int, default=0, help="seed of the Sobol design (default 0)")
    _add_read_options(i)
    i.add_argument("--out", metavar="FITTED.json",
                   help="write the fitted parameters (a file `simulate --params` reads)")
    i.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    i.set_defaults(handler=run_identify)


def run_process(args: argparse.Namespace) -> int:
    """Handler of ``vibrocapsule process``."""
    from ..experiment.processing import process_recordings, runs_to_dataset, runs_to_frame

    params = model_from_args(args)
    runs = process_recordings(args.files, params, read_options=_read_options(args),
                              transient_periods=args.transient, periods=args.periods,
                              frequency=args.frequency, duty=args.duty)
    if args.out:
        out = Path(args.out)
        if out.suffix.lower() == ".csv":
            runs_to_frame(runs).to_csv(out, index=False)
        elif out.suffix.lower() == ".nc":
            runs_to_dataset(runs).to_netcdf(out, engine="h5netcdf")
        else:
            raise DataFileError(f"{out}: --out must end in .csv or .nc")
    if args.json:
        print(json.dumps({"runs": [r.to_dict() for r in runs]}))
        return 0
    print(format_runs(runs))
    if args.out:
        print(f"table written to {args.out}")
    return 0


def format_runs(runs) -> str:
    """The runs as a table in the paper's units (Hz, mN, mm/s, W, mm/J)."""
    head = (f"{'file':<32} {'f [Hz]':>8} {'D':>6} {'P_d [mN]':>9} {'V_avg [mm/s]':>13} "
            f"{'P_avg [W]':>10} {'E_avg [mm/J]':>13}")
    lines = [head, "-" * len(head)]
    for r in runs:
        name = r.file if len(r.file) <= 32 else "..." + r.file[-29:]
        lines.append(f"{name:<32} {r.frequency:8.3f} {r.duty:6.3f} {r.amplitude * 1e3:9.1f} "
                     f"{r.average_velocity * MM:13.4f} {r.average_power:10.4f} "
                     f"{r.efficiency * MM:13.4f}")
    return "\n".join(lines)


def run_record(args: argparse.Namespace) -> int:
    """Handler of ``vibrocapsule record``."""
    from ..experiment.virtual_rig import (
        LVDT,
        Accelerometer,
        RigSensors,
        VoltageProbe,
        record_virtual,
    )

    params = model_from_args(args)
    excitation = PWMExcitation(P_d=args.amplitude, f=args.frequency, D=args.duty)

    def pick(cls, **kw):
        return cls(**{k: v for k, v in kw.items() if v is not None})

    sensors = RigSensors(
        lvdt=pick(LVDT, noise=args.lvdt_noise),
        accelerometer=None if args.no_accelerometer else pick(Accelerometer,
                                                              noise=args.accel_noise),
        voltage=pick(VoltageProbe, noise=args.voltage_noise, rise_time=args.rise_time),
        sampling_rate=args.sampling_rate,
    )
    duration = args.duration if args.duration is not None or args.periods else 10.0
    rec = record_virtual(params, excitation, duration=duration, periods=args.periods,
                         sensors=sensors, seed=args.seed, source=str(args.out))
    meta = {"source": "vibrocapsule virtual rig", "seed": args.seed,
            "P_d": excitation.P_d, "f": excitation.f, "D": excitation.D,
            "params": ",".join(f"{k}={v:.6g}" for k, v in params.to_dict().items())}
    write_recording(rec, args.out, metadata=meta)
    print(f"wrote {rec.n_samples} samples ({rec.duration:g} s at {rec.sampling_rate:g} Hz) "
          f"to {args.out}")
    return 0


def run_identify(args: argparse.Namespace) -> int:
    """Handler of ``vibrocapsule identify``."""
    from ..identification.fit import fit_stiffness_damping_least_squares

    params = model_from_args(args)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    recs = [read_recording(f, **_read_options(args)) for f in args.files]
    result = fit_stiffness_damping_least_squares(
        recs, params, fit=names, transient_periods=args.transient,
        bound_factor=args.bound_factor, use_acceleration=not args.no_acceleration,
        n_global=args.global_points, n_starts=args.starts, seed=args.seed,
    )
    if args.out:
        write_parameters(result.params, args.out)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    print(format_identification(result))
    if args.out:
        print(f"fitted parameters written to {args.out}")
    return 0


_PAPER_UNITS = {"k_1": (1e-3, "kN/m"), "k_2": (1e-3, "kN/m"), "k_3": (1e-3, "kN/m"),
                "c": (1.0, "N s/m"), "mu": (1.0, ""), "P_d": (1e3, "mN")}


def format_identification(result) -> str:
    """Fitted values with standard errors, in the units of Table 1."""
    lines = [f"vibrocapsule identify: {len(result.runs)} run(s), {result.n_simulations} "
             f"simulations, {result.wall_time:.2f} s, scaled residual RMS "
             f"{result.residual:.3g}"]
    for name, value in result.values.items():
        scale, unit = _PAPER_UNITS[name]
        lines.append(f"  {name:<4} = {value * scale:.5g} +/- {result.stderr[name] * scale:.2g} "
                     f"{unit}   (spread over runs {result.spread[name] * scale:.2g})")
    return "\n".join(lines)
