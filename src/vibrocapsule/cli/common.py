"""Options shared by subcommands: the model (preset or file) and the excitation."""

from __future__ import annotations

import argparse

from ..errors import ParameterError
from ..io.parameter_files import read_parameters
from ..parameters import CapsuleParameters
from ..presets import PRESETS, get_preset

#: Paper-unit display scales used in summaries.
MM = 1e3


def add_model_options(parser: argparse.ArgumentParser) -> None:
    """``--preset NAME`` or ``--params FILE`` (mutually exclusive; default case1)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--preset", metavar="NAME",
                       help=f"parameter preset ({', '.join(PRESETS)}; default case1)")
    group.add_argument("--params", metavar="FILE",
                       help="parameter file (JSON or TOML, keys as the paper's symbols, SI)")


def model_from_args(args: argparse.Namespace) -> CapsuleParameters:
    """The :class:`CapsuleParameters` selected by ``--preset`` / ``--params``."""
    if getattr(args, "params", None):
        return read_parameters(args.params)
    return get_preset(args.preset or "case1")


def add_excitation_options(parser: argparse.ArgumentParser, *, amplitude: float = 0.2826,
                           frequency: float = 9.0, duty: float = 0.5, note: str = "") -> None:
    """``--amplitude`` [N], ``--frequency`` [Hz] and ``--duty`` of Eq. (5), with defaults."""
    suffix = f", {note}" if note else ""
    parser.add_argument("--amplitude", type=float, default=amplitude, metavar="P_d",
                        help=f"PWM amplitude P_d [N] (default {amplitude:g}{suffix})")
    parser.add_argument("--frequency", type=float, default=frequency, metavar="f",
                        help=f"PWM frequency f [Hz] (default {frequency:g}{suffix})")
    parser.add_argument("--duty", type=float, default=duty, metavar="D",
                        help=f"duty cycle ratio D in (0, 1) (default {duty:g})")


def add_window_options(parser: argparse.ArgumentParser, *, transient: int, periods: int) -> None:
    """``--transient N_0`` and ``--periods N_a``."""
    parser.add_argument("--transient", type=int, default=transient, metavar="N_0",
                        help=f"periods discarded before averaging (default {transient})")
    parser.add_argument("--periods", type=int, default=periods, metavar="N_a",
                        help=f"periods in the averaging window (default {periods})")


def parse_state(text: str) -> tuple[float, float, float, float]:
    """Parse ``X_m,X_c,V_m,V_c`` (SI) for ``--initial``."""
    parts = [s.strip() for s in str(text).split(",")]
    if len(parts) != 4:
        raise ParameterError(
            f"--initial expects four comma-separated numbers X_m,X_c,V_m,V_c [SI]; got {text!r}"
        )
    try:
        return tuple(float(s) for s in parts)  # type: ignore[return-value]
    except ValueError:
        raise ParameterError(
            f"--initial expects four comma-separated numbers X_m,X_c,V_m,V_c [SI]; got {text!r}"
        ) from None
