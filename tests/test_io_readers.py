"""Readers and writers of recordings: CSV, LVM, TDMS (tests/data fixtures).

The fixtures are written by ``tests/data/make_fixtures.py``; the first test
regenerates them and checks the committed files are identical. The good
fixtures all hold the same 12 samples (the script's module constants), which
are the oracle for the unit conversions.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from vibrocapsule.errors import DataFileError
from vibrocapsule.experiment import Recording
from vibrocapsule.io.csv import read_csv, write_csv
from vibrocapsule.io.lvm import read_lvm, write_lvm
from vibrocapsule.io.recordings import read_recording, write_recording
from vibrocapsule.io.tdms import read_tdms

DATA = Path(__file__).parent / "data"
_spec = importlib.util.spec_from_file_location("make_fixtures", DATA / "make_fixtures.py")
fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fixtures)

UNITS_CSV_MAP = {"columns": {"time": "t", "displacement": "X", "acceleration": "acc",
                             "voltage": "U_s"},
                 "units": {"acceleration": "g", "voltage": "mV"}}


def test_fixtures_are_regenerated_identically(tmp_path):
    fixtures.main(tmp_path)
    made = sorted(p.name for p in tmp_path.iterdir())
    assert len(made) >= 25
    for name in made:
        assert (DATA / name).is_file(), f"{name} is not committed"
        assert (tmp_path / name).read_bytes() == (DATA / name).read_bytes(), name


@pytest.mark.parametrize(("name", "options"), [
    ("canonical.csv", {}),
    ("units.csv", UNITS_CSV_MAP),
    ("single_header.lvm", {}),
    ("segments.lvm", {}),
    ("no_x_column.lvm", {}),
    ("multi_x.lvm", {}),
    ("waveform.tdms", {}),
])
def test_good_fixture_reads_to_si(name, options):
    rec = read_recording(DATA / name, **options)
    # oracle: the generator's SI constants (unit factors: ms, mm, g = 9.80665, mV)
    np.testing.assert_allclose(rec.time, fixtures.TIME, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rec.displacement, fixtures.DISPLACEMENT, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(rec.acceleration, fixtures.ACCELERATION, rtol=1e-9)
    np.testing.assert_allclose(rec.voltage, fixtures.VOLTAGE, rtol=1e-9, atol=1e-12)
    assert rec.sampling_rate == pytest.approx(1000.0, rel=1e-9)
    assert rec.source == str(DATA / name)


def test_case3_csv_has_no_acceleration():
    rec = read_csv(DATA / "case3.csv")
    assert rec.acceleration is None and not rec.has_acceleration
    with pytest.raises(DataFileError, match="case3.csv: missing channel 'acceleration'"):
        read_csv(DATA / "case3.csv", require_acceleration=True)


def test_segments_are_concatenated():
    rec = read_lvm(DATA / "segments.lvm")
    assert rec.metadata["segments"] == 3
    assert rec.n_samples == fixtures.N


def test_tdms_channel_names_recorded():
    rec = read_tdms(DATA / "waveform.tdms")
    assert rec.channel_map == {"displacement": "LVDT", "acceleration": "Accelerometer",
                               "voltage": "Voltage"}


# (file, options, pieces the message must contain: file, channel or line, problem)
MALFORMED = [
    ("missing_channel.csv", {}, ["missing_channel.csv", "'voltage'", "missing channel"]),
    ("nonmonotonic.csv", {}, ["nonmonotonic.csv", "'time'", "line 8", "non-monotonic"]),
    ("duplicate_time.csv", {}, ["duplicate_time.csv", "'time'", "line 6", "duplicate time"]),
    ("nan.csv", {}, ["nan.csv", "'displacement'", "line 9", "non-finite"]),
    ("unknown_unit.csv", {}, ["unknown_unit.csv", "'displacement'", "unknown unit 'furlong'"]),
    ("empty.csv", {}, ["empty.csv", "empty"]),
    ("header_only.csv", {}, ["header_only.csv", "empty"]),
    ("bad_number.csv", {}, ["bad_number.csv", "'displacement'", "line 6", "'abc'"]),
    ("canonical.csv", {"units": {"voltage": "volts-ish"}},
     ["canonical.csv", "'voltage'", "unknown unit"]),
    ("canonical.csv", {"columns": {"voltage": "U"}}, ["canonical.csv", "'voltage'", "'U'"]),
    ("unterminated.lvm", {}, ["unterminated.lvm", "not terminated"]),
    ("lvm_missing_channel.lvm", {}, ["lvm_missing_channel.lvm", "'voltage'",
                                     "missing channel"]),
    ("lvm_nan.lvm", {}, ["lvm_nan.lvm", "'acceleration'", "line 25", "non-finite"]),
    ("lvm_nonmonotonic.lvm", {}, ["lvm_nonmonotonic.lvm", "'time'", "line 30",
                                  "non-monotonic"]),
    ("not_lvm.lvm", {}, ["not_lvm.lvm", "line 1", "not an LVM file"]),
    ("tdms_missing_channel.tdms", {}, ["tdms_missing_channel.tdms", "'voltage'",
                                       "missing channel"]),
    ("tdms_nonmonotonic.tdms", {}, ["tdms_nonmonotonic.tdms", "'time'", "sample 5",
                                    "non-monotonic"]),
    ("tdms_nan.tdms", {}, ["tdms_nan.tdms", "'voltage'", "sample 2", "non-finite"]),
    ("tdms_unknown_unit.tdms", {}, ["tdms_unknown_unit.tdms", "'displacement'",
                                    "unknown unit 'inch'"]),
    ("tdms_no_timing.tdms", {}, ["tdms_no_timing.tdms", "'time'", "wf_increment"]),
    ("corrupt.tdms", {}, ["corrupt.tdms", "not a readable TDMS file"]),
    ("empty.tdms", {}, ["empty.tdms", "empty"]),
]


@pytest.mark.parametrize(("name", "options", "pieces"), MALFORMED,
                         ids=[m[0] + (f"-{sorted(m[1])[0]}" if m[1] else "") for m in MALFORMED])
def test_malformed_file_error_names_file_channel_and_problem(name, options, pieces):
    with pytest.raises(DataFileError) as info:
        read_recording(DATA / name, **options)
    message = str(info.value)
    for piece in pieces:
        assert piece in message, (piece, message)


def test_unknown_suffix_and_missing_file(tmp_path):
    with pytest.raises(DataFileError, match="unknown recording format '.dat'"):
        read_recording(tmp_path / "x.dat")
    with pytest.raises(DataFileError, match="cannot read"):
        read_recording(tmp_path / "absent.csv")
    with pytest.raises(DataFileError, match="cannot read"):
        read_recording(tmp_path / "absent.tdms")


def test_unknown_channel_in_maps():
    with pytest.raises(DataFileError, match="unknown channel.*'speed'"):
        read_csv(DATA / "canonical.csv", columns={"speed": "v"})


@pytest.mark.parametrize("suffix", [".csv", ".tdms", ".lvm"])
def test_write_read_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(0)
    t = np.arange(500) * 1e-3
    rec = Recording(t, rng.normal(0, 1e-3, t.size), rng.normal(0, 50, t.size),
                    np.where(rng.random(t.size) < 0.5, 3.7, 0.0))
    path = write_recording(rec, tmp_path / f"r{suffix}")
    back = read_recording(path)
    # text formats keep 10 significant digits; TDMS is binary float64
    rtol = 0.0 if suffix == ".tdms" else 1e-9
    for name in ("time", "displacement", "acceleration", "voltage"):
        np.testing.assert_allclose(getattr(back, name), getattr(rec, name), rtol=rtol,
                                   atol=1e-300)
    assert back.sampling_rate == pytest.approx(1000.0, rel=1e-9)


def test_case3_round_trip_each_format(tmp_path):
    t = np.arange(50) * 1e-3
    rec = Recording(t, t * 0.0, None, np.ones_like(t))
    for suffix in (".csv", ".tdms", ".lvm"):
        back = read_recording(write_recording(rec, tmp_path / f"c{suffix}"))
        assert back.acceleration is None


def test_csv_comments_written_and_skipped(tmp_path):
    rec = read_csv(DATA / "canonical.csv")
    path = write_csv(rec, tmp_path / "c.csv", comments={"source": "test"})
    assert path.read_text().startswith("# source: test\n")
    back = read_csv(path)
    np.testing.assert_array_equal(back.voltage, rec.voltage)
    assert back.metadata["source"] == "test"


@pytest.mark.parametrize("suffix", [".csv", ".tdms", ".lvm"])
def test_metadata_is_stored_in_every_format(tmp_path, suffix):
    rec = read_csv(DATA / "canonical.csv")
    path = write_recording(rec, tmp_path / f"m{suffix}", metadata={"seed": 7, "f": 9.0})
    back = read_recording(path)
    if suffix == ".lvm":
        assert json.loads(back.metadata["Description"]) == {"seed": 7, "f": 9.0}
    else:
        assert str(back.metadata["seed"]) == "7" and float(back.metadata["f"]) == 9.0


def test_lvm_decimal_comma_and_separator(tmp_path):
    text = (DATA / "single_header.lvm").read_text(encoding="latin-1")
    body = text.replace("Decimal_Separator\t.", "Decimal_Separator\t,")
    head, data = body.split("X_Value", 1)
    data = data.replace(".", ",")
    (tmp_path / "comma.lvm").write_text(head + "X_Value" + data, encoding="latin-1")
    rec = read_lvm(tmp_path / "comma.lvm")
    np.testing.assert_allclose(rec.displacement, fixtures.DISPLACEMENT, rtol=1e-9)


def test_lvm_writer_segments(tmp_path):
    rec = read_csv(DATA / "canonical.csv")
    path = write_lvm(rec, tmp_path / "s.lvm", segments=4)
    assert path.read_text(encoding="latin-1").count("***End_of_Header***") == 5
    np.testing.assert_allclose(read_lvm(path).time, rec.time, rtol=0, atol=1e-12)


def test_recording_validation():
    t = np.arange(4) * 1e-3
    with pytest.raises(DataFileError, match="empty"):
        Recording(np.array([]), np.array([]), None, np.array([]))
    with pytest.raises(DataFileError, match="'voltage' has 3 samples but 'time' has 4"):
        Recording(t, t, None, t[:3])
    with pytest.raises(DataFileError, match="missing channel 'displacement'"):
        Recording(t, None, None, t)
    with pytest.raises(DataFileError, match="duplicate time"):
        Recording(np.array([0.0, 1.0, 1.0]), np.zeros(3), None, np.zeros(3))


def test_tdms_group_selection(tmp_path):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    path = tmp_path / "two.tdms"
    wf = {"wf_start_offset": 0.0, "wf_increment": 1e-3}
    with TdmsWriter(str(path)) as w:
        w.write_segment([
            RootObject(), GroupObject("Settings"),
            ChannelObject("Settings", "gain", np.ones(3)),
            GroupObject("Run 2"),
            ChannelObject("Run 2", "displacement", fixtures.DISPLACEMENT, wf),
            ChannelObject("Run 2", "voltage", fixtures.VOLTAGE, wf),
        ])
    rec = read_tdms(path)  # the first group with displacement and voltage
    assert rec.metadata["group"] == "Run 2" and rec.acceleration is None
    np.testing.assert_allclose(rec.time, fixtures.TIME, atol=1e-15)
    with pytest.raises(DataFileError, match="no group 'Run 9'; groups are Settings, Run 2"):
        read_tdms(path, group="Run 9")


def test_csv_semicolon_delimiter(tmp_path):
    text = (DATA / "canonical.csv").read_text().replace(",", ";")
    (tmp_path / "semi.csv").write_text(text)
    rec = read_csv(tmp_path / "semi.csv", delimiter=";")
    np.testing.assert_allclose(rec.voltage, fixtures.VOLTAGE)
