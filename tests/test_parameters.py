"""Parameters, presets, units at the edges and parameter files."""

from __future__ import annotations

import json
import math

import pytest

from vibrocapsule import CapsuleParameters, ParameterError, PWMExcitation, get_preset
from vibrocapsule.io.parameter_files import read_parameters, write_parameters
from vibrocapsule.parameters import EXCITATION_FIELDS, PHYSICAL_FIELDS

# Table 1, Case 1, in the paper's units, and the same values converted by hand to SI.
CASE1_SI = {
    "M_c": 0.08242, "M_m": 0.0152, "mu": 0.3117, "G_1": 0.0, "G_2": 0.0034, "G_3": 0.0,
    "k_1": 40.0, "k_2": 16350.0, "k_3": 12270.0, "c": 0.53, "k_i": 0.055, "R_s": 0.72,
    "g": 9.81,
}
# Table 2 (standard-sized capsule) in SI; k_i and R_s from Table 1.
STANDARD_SI = {
    "M_c": 0.006, "M_m": 0.00212, "mu": 0.2293, "G_1": 0.0, "G_2": 0.001, "G_3": 0.0,
    "k_1": 47.0, "k_2": 18800.0, "k_3": 14100.0, "c": 0.33, "k_i": 0.055, "R_s": 0.72,
}


@pytest.mark.parametrize("name", sorted(CASE1_SI))
def test_case1_preset_converted_to_si(name):
    assert getattr(get_preset("case1"), name) == pytest.approx(CASE1_SI[name], rel=1e-12)


@pytest.mark.parametrize("name", sorted(STANDARD_SI))
def test_standard_preset_converted_to_si(name):
    assert getattr(get_preset("standard"), name) == pytest.approx(STANDARD_SI[name], rel=1e-12)


def test_case3_masses_and_stiffness():
    p = get_preset("case3")
    assert (p.M_c, p.M_m, p.k_2, p.c) == pytest.approx((0.08626, 0.00977, 28000.0, 0.99))


def test_static_friction_eq7():
    p = get_preset("case2")
    assert p.static_friction == pytest.approx(0.2771 * (0.0152 + 0.08242) * 9.81, rel=1e-14)


def test_excitation_from_paper_units():
    e = PWMExcitation.from_paper_units(P_d=183.3, f=16.0, D=0.5)
    assert e.P_d == pytest.approx(0.1833)
    assert e.period == pytest.approx(1 / 16)


def test_excitation_force_eq5_closed_on_interval():
    e = PWMExcitation(P_d=0.1, f=10.0, D=0.25)
    assert e.force(0.0) == 0.1
    assert e.force(0.0249) == 0.1
    assert e.force(0.03) == 0.0
    assert e.force(0.1) == 0.1


def test_unknown_preset_lists_valid_names():
    with pytest.raises(ParameterError, match="case1, case2, case3, standard"):
        get_preset("case9")


def _invalid_values(spec):
    values = [math.nan, math.inf, -math.inf, "abc"]
    values.append(spec.lower - 1.0)
    if not spec.lower_inclusive:
        values.append(spec.lower)
    if not math.isinf(spec.upper):
        values.append(spec.upper + 0.5)
        if not spec.upper_inclusive:
            values.append(spec.upper)
    return values


PHYSICAL_CASES = [(s, v) for s in PHYSICAL_FIELDS for v in _invalid_values(s)]
EXCITATION_CASES = [(s, v) for s in EXCITATION_FIELDS for v in _invalid_values(s)]


@pytest.mark.parametrize(("spec", "value"), PHYSICAL_CASES,
                         ids=[f"{s.name}={v}" for s, v in PHYSICAL_CASES])
def test_invalid_physical_parameter_names_field_value_range(spec, value):
    base = get_preset("case1").to_dict()
    base[spec.name] = value
    with pytest.raises(ParameterError) as info:
        CapsuleParameters(**base)
    msg = str(info.value)
    assert f"`{spec.name}`" in msg
    assert spec.range_text() in msg
    assert repr(value if isinstance(value, str) else float(value)) in msg


@pytest.mark.parametrize(("spec", "value"), EXCITATION_CASES,
                         ids=[f"{s.name}={v}" for s, v in EXCITATION_CASES])
def test_invalid_excitation_names_field_value_range(spec, value):
    base = {"P_d": 0.1, "f": 10.0, "D": 0.5}
    base[spec.name] = value
    with pytest.raises(ParameterError) as info:
        PWMExcitation(**base)
    assert f"`{spec.name}`" in str(info.value)
    assert spec.range_text() in str(info.value)


def test_error_message_format_example():
    with pytest.raises(ParameterError) as info:
        get_preset("case1").replace(k_2=-3.0)
    assert str(info.value) == (
        "`k_2` (forward constraint stiffness) must be finite and >= 0 N/m; got -3.0"
    )


def test_duty_range_message():
    with pytest.raises(ParameterError, match=r"`D` \(duty cycle ratio\) must be finite and "
                                             r"in \(0, 1\); got 1.0"):
        PWMExcitation(P_d=0.1, f=1.0, D=1.0)


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_parameter_file_round_trip(tmp_path, suffix):
    p = get_preset("case3")
    path = write_parameters(p, tmp_path / f"p{suffix}")
    assert read_parameters(path) == p


def test_parameter_file_g_optional(tmp_path):
    data = get_preset("case1").to_dict()
    del data["g"]
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    assert read_parameters(path).g == 9.81


def test_parameter_file_unknown_key(tmp_path):
    data = get_preset("case1").to_dict() | {"k_4": 1.0}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ParameterError, match=r"p\.json: unknown parameter key\(s\) 'k_4'"):
        read_parameters(path)


def test_parameter_file_missing_key(tmp_path):
    data = get_preset("case1").to_dict()
    del data["c"]
    path = tmp_path / "p.toml"
    path.write_text("\n".join(f"{k} = {v}" for k, v in data.items()))
    with pytest.raises(ParameterError, match=r"p\.toml: missing parameter key\(s\) 'c'"):
        read_parameters(path)


def test_parameter_file_bad_value_names_path(tmp_path):
    data = get_preset("case1").to_dict() | {"mu": -0.1}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ParameterError, match=r"p\.json: `mu`"):
        read_parameters(path)


def test_parameter_file_malformed(tmp_path):
    from vibrocapsule import DataFileError

    path = tmp_path / "p.json"
    path.write_text("{not json")
    with pytest.raises(DataFileError, match=r"p\.json: not valid JSON"):
        read_parameters(path)
