"""sortie.trace: the time column, and signals found by quantity and unit from JSBSim's suffixes."""

import math

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_array_equal

from sortie.errors import AnalysisError
from sortie.trace import (
    QUANTITIES,
    TIME_COLUMN,
    UNIT_SUFFIXES,
    Signal,
    find_signal,
    signal_columns,
    signal_values,
)
from sortie.units import DEG, FT, KT


def test_time_column_is_the_trace_files_first_column_name():
    assert TIME_COLUMN == "time_s"


def test_unit_suffixes_give_each_unit_in_si():
    assert UNIT_SUFFIXES["deg"] == ("angle", DEG) and UNIT_SUFFIXES["rad"] == ("angle", 1.0)
    assert UNIT_SUFFIXES["deg_sec"] == ("angular rate", DEG) and UNIT_SUFFIXES["rad_sec"] == ("angular rate", 1.0)
    assert UNIT_SUFFIXES["ft"] == ("length", FT) and UNIT_SUFFIXES["mt"] == ("length", 1.0)
    assert UNIT_SUFFIXES["fps"] == ("speed", FT) and UNIT_SUFFIXES["kts"] == ("speed", KT)
    assert UNIT_SUFFIXES["norm"][1] == 1.0


def test_every_quantity_has_a_dimension_of_the_vocabulary():
    dimensions = {d for d, _ in UNIT_SUFFIXES.values()} | {"pure number"}
    assert {d for d, _ in QUANTITIES.values()} <= dimensions


def test_columns_prefer_the_unit_asked_for_then_the_others_of_its_dimension():
    assert signal_columns("alpha", "rad") == ("aero/alpha-rad", "aero/alpha-deg")
    assert signal_columns("alpha", "deg") == ("aero/alpha-deg", "aero/alpha-rad")
    assert signal_columns("q", "deg_sec") == ("velocities/q-deg_sec", "velocities/q-rad_sec")
    assert signal_columns("aileron", "deg") == ("fcs/aileron-pos-deg", "fcs/aileron-pos-rad",
                                                "fcs/left-aileron-pos-deg", "fcs/left-aileron-pos-rad")
    assert signal_columns("mach", None) == ("velocities/mach",)
    assert signal_columns("velocities/vg", "fps") == ("velocities/vg-fps", "velocities/vg-kts")  # a bare stem


@pytest.mark.parametrize(("columns", "quantity", "unit", "expected"), [
    (["aero/alpha-rad"], "alpha", "rad", Signal("aero/alpha-rad", 1.0)),
    (["aero/alpha-deg"], "alpha", "rad", Signal("aero/alpha-deg", DEG)),
    (["aero/alpha-rad"], "alpha", "deg", Signal("aero/alpha-rad", 1.0 / DEG)),
    (["aero/alpha-deg", "aero/alpha-rad"], "alpha", "rad", Signal("aero/alpha-rad", 1.0)),  # no conversion first
    (["velocities/vt-fps", "velocities/u-fps"], "airspeed", "fps", Signal("velocities/vt-fps", 1.0)),
    (["velocities/u-fps"], "airspeed", "fps", Signal("velocities/u-fps", 1.0)),
    (["position/h-sl-ft"], "altitude", "mt", Signal("position/h-sl-ft", FT)),
    (["velocities/vg-kts"], "velocities/vg", "fps", Signal("velocities/vg-kts", KT / FT)),
    (["velocities/mach"], "mach", None, Signal("velocities/mach", 1.0)),
    (["aero/beta-deg"], "alpha", "rad", None),
], ids=["as-is", "deg-to-rad", "rad-to-deg", "prefers-as-is", "vt", "u-for-vt", "ft-to-m", "stem-kts-to-fps",
        "no-suffix", "absent"])
def test_find_signal(columns, quantity, unit, expected):
    assert find_signal(columns, quantity, unit) == expected


def test_values_are_converted_to_the_unit_asked_for():
    trace = pd.DataFrame({TIME_COLUMN: [0.0, 1.0], "aero/alpha-deg": [0.0, 180.0], "velocities/q-rad_sec": [0.1, -0.2],
                          "velocities/vtrue-kts": [100.0, 200.0]})
    alpha = signal_values(trace, "alpha", "rad")
    assert alpha.dtype == np.float64 and alpha[1] == math.pi
    assert_array_equal(signal_values(trace, "q", "deg_sec"), [math.degrees(0.1), math.degrees(-0.2)])
    assert_array_equal(signal_values(trace, "q", "rad_sec"), [0.1, -0.2])  # unchanged, bit for bit
    np.testing.assert_allclose(signal_values(trace, "velocities/vtrue", "fps"), [168.78098571, 337.56197142], rtol=1e-10)


def test_a_missing_signal_names_the_columns_looked_for():
    trace = pd.DataFrame({TIME_COLUMN: [0.0], "aero/beta-deg": [1.0]})
    assert signal_values(trace, "alpha", "rad", required=False) is None
    with pytest.raises(AnalysisError, match=r"trace lacks the alpha signal \(aero/alpha-rad or aero/alpha-deg\)"):
        signal_values(trace, "alpha", "rad")


@pytest.mark.parametrize(("quantity", "unit", "message"), [
    ("alpha", "furlong", r"unknown unit 'furlong' for alpha: expected one of rad, deg, .*norm"),
    ("alpha", "fps", r"alpha is an angle, not a speed \('fps'\): ask for it in 'rad' or 'deg'"),
    ("airspeed", "rad", r"airspeed is a speed, not an angle \('rad'\): ask for it in 'fps' or 'kts'"),
    ("alpha", None, r"alpha is an angle: ask for it in 'rad' or 'deg'"),
    ("mach", "norm", r"mach is a pure number, not a normalised value \('norm'\): ask for it with unit=None"),
    ("angle of attack", "rad", r"unknown quantity 'angle of attack': expected one of alpha, beta, .*mach"),
], ids=["unknown-unit", "wrong-dimension", "wrong-dimension-speed", "missing-unit", "unit-for-pure-number",
        "unknown-quantity"])
def test_a_unit_it_cannot_find_is_a_clear_error(quantity, unit, message):
    trace = pd.DataFrame({TIME_COLUMN: [0.0], "aero/alpha-deg": [1.0], "velocities/vt-fps": [500.0],
                          "velocities/mach": [0.5]})
    with pytest.raises(AnalysisError, match=message):
        signal_values(trace, quantity, unit)
