"""sortie.units: each constant's SI value, against published conversion factors (NIST SP 811)."""

import math

import pytest

from sortie.units import DEG, FT, G0, IN, KT, LB, LBF, SLUG, XML_LENGTH_UNITS


@pytest.mark.parametrize(("unit", "si_value"), [
    (FT, 0.3048),  # exact by definition
    (IN, 0.0254),  # exact by definition
    (LB, 0.45359237),  # exact by definition
    (G0, 9.80665),  # exact by definition
    (LBF, 4.4482216152605),  # exact: LB * G0
], ids=["ft", "in", "lb", "g0", "lbf"])
def test_defined_values_are_exact(unit, si_value):
    assert unit == si_value


@pytest.mark.parametrize(("unit", "si_value"), [
    (KT, 0.5144444),  # NIST: 1 kt = 5.144 444 E-01 m/s
    (SLUG, 14.59390),  # NIST: 1 slug = 1.459 390 E+01 kg
    (DEG, 1.745329e-2),  # NIST: 1 degree = 1.745 329 E-02 rad
], ids=["kt", "slug", "deg"])
def test_derived_values_match_published_factors(unit, si_value):
    assert unit == pytest.approx(si_value, rel=1e-6)  # NIST gives seven significant digits


def test_conversions_multiply_into_si_and_divide_out_of_it():
    assert 1000.0 * FT == pytest.approx(304.8, rel=1e-15)
    assert 304.8 / FT == pytest.approx(1000.0, rel=1e-15)
    assert 12.0 * IN / FT == pytest.approx(1.0, rel=1e-15)  # an inch is a twelfth of a foot
    assert 1.0 * KT / FT == pytest.approx(1.6878098571, rel=1e-10)  # 1 kt in ft/s
    assert G0 / FT == pytest.approx(32.17404856, rel=1e-9)  # standard gravity in ft/s^2
    assert 1.0 * FT**2 == pytest.approx(0.09290304, rel=1e-15)  # 1 ft^2 in m^2 (exact)
    assert 180.0 * DEG == math.pi
    assert math.degrees(1.0) == 1.0 / DEG  # rad -> deg as the standard library does it


def test_slug_is_the_mass_one_pound_force_accelerates_at_one_foot_per_second_squared():
    assert SLUG * FT == pytest.approx(LBF, rel=1e-15)
    assert SLUG / LB == pytest.approx(G0 / FT, rel=1e-15)  # 1 slug = 32.174 lb


def test_xml_length_units_are_in_metres():
    assert dict(XML_LENGTH_UNITS) == {"M": 1.0, "FT": FT, "IN": IN}
    assert XML_LENGTH_UNITS["IN"] / XML_LENGTH_UNITS["FT"] == 1.0 / 12.0
    with pytest.raises(TypeError):
        XML_LENGTH_UNITS["YD"] = 0.9144  # read-only
