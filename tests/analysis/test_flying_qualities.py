"""Flying-qualities levels and margins against the MIL-F-8785C tables."""

from __future__ import annotations

import math

import pytest

from sortie.analysis.flying_qualities import grade_flying_qualities
from sortie.analysis.identification import ModeEstimate, ModeFit
from sortie.errors import AnalysisError


def complex_mode(name, omega_n, zeta, omega_std=0.001, zeta_std=0.001):
    sigma, omega = -zeta * omega_n, omega_n * math.sqrt(abs(1 - zeta**2))  # only the numbers are graded
    return ModeFit(name, "complex", sigma, omega, omega_n, omega_std, zeta, zeta_std, 2 * math.pi / max(omega, 1e-9))


def real_mode(name, lam, std):
    stable = lam < 0
    return ModeFit(name, "real", lam, 0.0, time_constant_s=-1 / lam if stable else None,
                   time_constant_std_s=std / lam**2 if stable else None,
                   time_to_double_s=None if stable else math.log(2) / lam,
                   time_to_double_std_s=None if stable else math.log(2) * std / lam**2)


def estimate(*modes):
    return ModeEstimate("test", modes, (), (), (0.0, 1.0), 50.0, {}, {}, ())


@pytest.mark.parametrize(("zeta", "category", "level"), [
    (0.50, "A", 1), (0.30, "A", 2), (0.20, "A", 3), (0.10, "A", 4), (0.32, "B", 1), (1.5, "A", 2), (2.5, "B", 3),
])
def test_short_period_damping_levels(zeta, category, level):
    result = grade_flying_qualities([estimate(complex_mode("short period", 3.0, zeta))], "IV", category)
    assert result.criterion("short-period damping").level == level


def test_margin_in_standard_errors_and_indeterminacy():
    sure = grade_flying_qualities([estimate(complex_mode("short period", 3.0, 0.40, zeta_std=0.01))])
    close = grade_flying_qualities([estimate(complex_mode("short period", 3.0, 0.36, zeta_std=0.01))])
    assert sure.criterion("short-period damping").margin_std == pytest.approx(5.0)  # (0.40 - 0.35) / 0.01
    assert sure.criterion("short-period damping").determinate
    assert close.criterion("short-period damping").margin_std == pytest.approx(1.0)
    assert not close.criterion("short-period damping").determinate


def test_cap_and_the_category_a_frequency_minimum():
    fast = grade_flying_qualities([estimate(complex_mode("short period", 3.0, 0.5))], "IV", "A", (10.0, 0.1))
    slow = grade_flying_qualities([estimate(complex_mode("short period", 0.8, 0.5))], "IV", "A", (1.0, 0.01))
    assert fast.criterion("CAP [1/(g s^2)]").value == pytest.approx(0.9) and fast.criterion("CAP [1/(g s^2)]").level == 1
    # CAP 0.64 is inside Level 1 but omega_sp 0.8 < 1.0 rad/s: Level 2
    assert slow.criterion("CAP [1/(g s^2)]").level == 2


def test_lateral_criteria():
    modes = (complex_mode("dutch roll", 1.2, 0.25), real_mode("roll", -1 / 0.8, 0.01), real_mode("spiral", 0.05, 0.001))
    result = grade_flying_qualities([estimate(*modes)], "IV", "A")
    assert result.criterion("Dutch roll damping").level == 1
    assert result.criterion("Dutch roll zeta*omega_n [rad/s]").level == 2  # 0.30 < 0.35
    assert result.criterion("roll time constant [s]").level == 1
    double = result.criterion("spiral time to double [s]")
    assert double.value == pytest.approx(math.log(2) / 0.05) and double.level == 1  # 13.9 s >= 12 s


def test_unexcited_modes_are_not_graded_and_bad_choices_rejected():
    mode = complex_mode("phugoid", 0.1, 0.02)
    unexcited = ModeFit(**{**mode.__dict__, "excited": False})
    assert grade_flying_qualities([estimate(unexcited)]).criteria == ()
    assert grade_flying_qualities([estimate(mode)]).criterion("phugoid damping").level == 2
    with pytest.raises(AnalysisError, match="aircraft class"):
        grade_flying_qualities([], "V", "A")
