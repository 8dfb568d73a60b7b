"""One bench recording of the rig of Section 2.2, in SI units.

The DAQ of Fig. 3 samples three channels at 1 kHz: the capsule displacement
``X_l`` (LVDT), the inner-mass acceleration (accelerometer, absent for Case 3)
and the solenoid voltage ``U_s``. A :class:`Recording` holds them on one time
base, validated on construction, whatever file they came from.

Units of the channels are converted to SI by :func:`to_si` using the tables of
:data:`UNITS`; an unknown unit is an error rather than a silent guess.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DataFileError

#: Standard gravity, the unit ``g`` of accelerometers (not the local ``g`` of Eq. (7)). [m/s^2]
STANDARD_GRAVITY_UNIT = 9.80665

#: The canonical channel names, in the order of the canonical CSV header.
CHANNELS = ("time", "displacement", "acceleration", "voltage")

#: SI unit of each canonical channel.
SI_UNITS = {"time": "s", "displacement": "m", "acceleration": "m/s^2", "voltage": "V"}

#: Accepted unit spellings per channel and their factor to SI.
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0},
    "displacement": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6},
    "acceleration": {
        "m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "m s^-2": 1.0, "mm/s^2": 1e-3,
        "g": STANDARD_GRAVITY_UNIT, "mg": 1e-3 * STANDARD_GRAVITY_UNIT,
    },
    "voltage": {"v": 1.0, "mv": 1e-3, "kv": 1e3},
}

#: Default channel names looked for in files when no map is given (case-insensitive).
DEFAULT_ALIASES: dict[str, tuple[str, ...]] = {
    "time": ("time", "t", "x_value"),
    "displacement": ("displacement", "lvdt", "x_c", "x_l", "capsule displacement"),
    "acceleration": ("acceleration", "accelerometer", "a_m", "inner-mass acceleration"),
    "voltage": ("voltage", "u_s", "solenoid voltage"),
}


def to_si(channel: str, unit: str | None, source: str) -> float:
    """Factor converting ``channel`` values in ``unit`` to SI.

    Parameters
    ----------
    channel : {"time", "displacement", "acceleration", "voltage"}
    unit : str or None
        Unit spelling as found in a file or given by the user; ``None`` or an
        empty string means SI.
    source : str
        File name used in the error message.

    Raises
    ------
    DataFileError
        If ``unit`` is not one of :data:`UNITS` for ``channel``.
    """
    if unit is None or not str(unit).strip():
        return 1.0
    table = UNITS[channel]
    key = str(unit).strip()
    if key in table:
        return table[key]
    if key.lower() in table:
        return table[key.lower()]
    valid = ", ".join(table)
    raise DataFileError(
        f"{source}: channel {channel!r}: unknown unit {unit!r}; valid units are {valid}"
    )


def check_channel(source: str, name: str, values: np.ndarray,
                  locate: Callable[[int], str] | None = None) -> np.ndarray:
    """Return ``values`` as a finite 1-D float array or raise :class:`DataFileError`.

    ``locate(i)`` turns a sample index into a place in the file (``"line 17"``);
    the default is ``"sample i"``.
    """
    where = locate or (lambda i: f"sample {i}")
    arr = np.asarray(values, dtype=float).reshape(-1)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise DataFileError(
            f"{source}: channel {name!r}: non-finite value {float(arr[i])!r} at {where(i)} "
            f"({bad.size} such sample(s))"
        )
    return arr


def check_time(source: str, time: np.ndarray,
               locate: Callable[[int], str] | None = None) -> None:
    """Raise :class:`DataFileError` unless ``time`` strictly increases."""
    where = locate or (lambda i: f"sample {i}")
    dt = np.diff(time)
    dup = np.flatnonzero(dt == 0.0)
    back = np.flatnonzero(dt < 0.0)
    if dup.size and (not back.size or dup[0] < back[0]):
        i = int(dup[0]) + 1
        raise DataFileError(
            f"{source}: channel 'time': duplicate time {float(time[i])!r} s at {where(i)}"
        )
    if back.size:
        i = int(back[0]) + 1
        raise DataFileError(
            f"{source}: channel 'time': non-monotonic time at {where(i)} "
            f"({float(time[i])!r} s after {float(time[i - 1])!r} s)"
        )


@dataclass(frozen=True)
class Recording:
    """Sampled channels of one experimental (or virtual) run, SI units.

    Parameters
    ----------
    time : ndarray
        Sample times, strictly increasing. [s]
    displacement : ndarray
        Capsule displacement ``X_l`` measured by the LVDT (Eq. (1)). [m]
    acceleration : ndarray or None
        Inner-mass acceleration from the accelerometer; ``None`` when it was not
        recorded (Case 3, Section 2.2). [m/s^2]
    voltage : ndarray
        Solenoid voltage ``U_s`` (Eqs. (2)-(3)). [V]
    sampling_rate : float, optional
        Sampling rate; default ``1 / median(diff(time))``. [Hz]
    source : str
        Where the data came from (a path, or ``"<memory>"``).
    channel_map : dict
        Canonical channel name -> the name it had in the source.
    metadata : dict
        Anything else (file properties; the virtual rig's ground truth).

    Raises
    ------
    DataFileError
        If a channel is not finite, lengths differ, there are fewer than two
        samples, or ``time`` does not strictly increase.

    Examples
    --------
    >>> import numpy as np
    >>> from vibrocapsule.experiment import Recording
    >>> t = np.arange(5) * 1e-3
    >>> r = Recording(t, 0 * t, None, 3.7 + 0 * t)
    >>> r.sampling_rate, r.has_acceleration
    (1000.0, False)
    """

    time: np.ndarray
    displacement: np.ndarray
    acceleration: np.ndarray | None
    voltage: np.ndarray
    sampling_rate: float | None = None
    source: str = "<memory>"
    channel_map: Mapping[str, str] = field(default_factory=dict)
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        src = self.source
        t = check_channel(src, "time", self.time)
        if t.size == 0:
            raise DataFileError(f"{src}: recording is empty (no samples)")
        if t.size < 2:
            raise DataFileError(f"{src}: recording has a single sample; need at least 2")
        check_time(src, t)
        arrays = {"time": t}
        for name in ("displacement", "acceleration", "voltage"):
            value = getattr(self, name)
            if value is None:
                if name != "acceleration":
                    raise DataFileError(f"{src}: missing channel {name!r}")
                arrays[name] = None
                continue
            arr = check_channel(src, name, value)
            if arr.shape != t.shape:
                raise DataFileError(
                    f"{src}: channel {name!r} has {arr.size} samples but 'time' has {t.size}"
                )
            arrays[name] = arr
        for name, arr in arrays.items():
            if arr is not None:
                arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        rate = self.sampling_rate
        if rate is None:
            rate = 1.0 / float(np.median(np.diff(t)))
        rate = float(rate)
        if not np.isfinite(rate) or rate <= 0:
            raise DataFileError(f"{src}: sampling rate must be > 0 Hz; got {rate!r}")
        object.__setattr__(self, "sampling_rate", rate)
        object.__setattr__(self, "channel_map", dict(self.channel_map))
        object.__setattr__(self, "metadata", dict(self.metadata))

    @property
    def has_acceleration(self) -> bool:
        """Whether the inner-mass acceleration was recorded."""
        return self.acceleration is not None

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """``time[-1] - time[0]``. [s]"""
        return float(self.time[-1] - self.time[0])

    def channels(self) -> dict[str, np.ndarray]:
        """The recorded channels by canonical name (acceleration omitted when absent)."""
        out = {"time": self.time, "displacement": self.displacement}
        if self.acceleration is not None:
            out["acceleration"] = self.acceleration
        out["voltage"] = self.voltage
        return out

    def to_frame(self):
        """The channels as a :class:`pandas.DataFrame` indexed by time [SI]."""
        import pandas as pd

        data = self.channels()
        t = data.pop("time")
        return pd.DataFrame(data, index=pd.Index(t, name="time"))

    def to_dataset(self):
        """The channels as an :class:`xarray.Dataset` on the ``time`` dimension [SI]."""
        import xarray as xr

        data = self.channels()
        t = data.pop("time")
        ds = xr.Dataset(
            {k: ("time", v, {"units": SI_UNITS[k]}) for k, v in data.items()},
            coords={"time": ("time", t, {"units": "s"})},
        )
        ds.attrs.update({"source": self.source, "sampling_rate": self.sampling_rate})
        return ds


def find_channel(available: list[str], channel: str, explicit: str | None) -> str | None:
    """Name in ``available`` that holds ``channel`` (explicit map, else aliases), or None."""
    lower = {a.strip().lower(): a for a in available}
    if explicit is not None:
        return lower.get(explicit.strip().lower())
    for alias in DEFAULT_ALIASES[channel]:
        if alias in lower:
            return lower[alias]
    return None


def check_maps(columns: Mapping[str, str] | None, units: Mapping[str, str] | None,
               source: str) -> tuple[dict[str, str], dict[str, str]]:
    """Validate user channel/unit maps (keys must be canonical channel names)."""
    cols = dict(columns or {})
    unts = dict(units or {})
    for label, mapping in (("column", cols), ("unit", unts)):
        bad = sorted(set(mapping) - set(CHANNELS))
        if bad:
            raise DataFileError(
                f"{source}: unknown channel(s) {', '.join(map(repr, bad))} in the {label} map; "
                f"valid channels are {', '.join(CHANNELS)}"
            )
    for ch, unit in unts.items():
        to_si(ch, unit, source)
    return cols, unts
