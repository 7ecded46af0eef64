"""Is the linearization smooth in its trim point: synthetic families of linear models stepped in the trim."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sortie.analysis.identification import ModeEstimate, ModeFit
from sortie.analysis.linear_model import LinearModel
from sortie.analysis.linear_modes import classify_modes
from sortie.analysis.mode_comparison import compare_modes
from sortie.analysis.mode_names import ModeName
from sortie.analysis.reference_reliability import (
    TRIM_STEP_FRACTIONS,
    check_columns,
    check_smoothness,
    describe_column,
    describe_unsmooth,
)

STATES = ("aero/alpha-rad", "velocities/q-rad_sec", "velocities/vt-fps", "attitude/theta-rad")


def _pair(omega_n, zeta):
    sigma, omega = -zeta * omega_n, omega_n * math.sqrt(1.0 - zeta**2)
    return np.array([[sigma, omega], [-omega, sigma]])


def _model(sp=(3.0, 0.4), ph=(0.28, 0.077), phugoid_roots=None, condition=None):
    """A short period in (alpha, q) and a phugoid in (vt, theta), mixed a little; ``phugoid_roots``: two
    real roots in its place (a phugoid split)."""
    a = np.zeros((4, 4))
    a[:2, :2] = _pair(*sp)
    a[2:, 2:] = np.diag(phugoid_roots) if phugoid_roots is not None else _pair(*ph)
    mix = np.eye(4) + 0.05 * np.random.default_rng(1).uniform(-1.0, 1.0, (4, 4))
    a = mix @ a @ np.linalg.inv(mix)
    return LinearModel(a, np.ones((4, 1)), np.eye(4), np.zeros((4, 1)), STATES, ("fcs/elevator-cmd-norm",), STATES,
                       condition or {})


def _longitudinal(**kwargs):
    return classify_modes(_model(**kwargs))


def _stepped(at):
    """Each of TRIM_STEP_FRACTIONS -> the modes ``at(fraction)`` gives."""
    return {f: at(f) for f in TRIM_STEP_FRACTIONS}


def _smooth(f):
    # a smooth model: the phugoid's zeta with an elasticity of 3 to the airspeed, its omega_n falling as
    # 1/V, the short period's omega_n rising with V, with curvature
    return _longitudinal(sp=(3.0 * (1 + f + 5 * f**2), 0.4), ph=(0.28 / (1 + f), 0.077 * (1 + 3 * f)))


def test_a_smooth_family_is_smooth():
    check = check_smoothness(_smooth(0.0), _stepped(_smooth), "the trim's airspeed")
    assert check.unsmooth == () and check.missing == ()
    assert check.reliable("phugoid") and check.reliable("short period")
    assert max(check.kinks_percent.values()) < 0.01  # O(step^2): 5 f^2 at 0.5 % is 1e-4 of the value
    assert describe_unsmooth(check) == ""


def test_a_jump_at_one_stepped_trim_makes_the_mode_not_reliable():
    # the stock c172p at 7200 ft: its phugoid zeta 0.0772 at 86.82 kt, 0.0838 at 87.32 kt
    def jumpy(f):
        return _longitudinal(ph=(0.28, 0.0838 if f == 0.0025 else 0.0772))

    check = check_smoothness(jumpy(0.0), _stepped(jumpy), "the trim's airspeed")
    assert "phugoid zeta" in check.unsmooth and not check.reliable("phugoid")
    assert check.reliable("short period")
    # a spike d at one of five points lies 0.7 d off their least-squares line (1 - 1/5 - x^2 / sum x^2 = 0.7)
    assert check.kinks_percent["phugoid zeta"] == pytest.approx(100 * 0.7 * 0.0066 / 0.0772, rel=1e-6)
    assert "phugoid zeta" in describe_unsmooth(check) and "not reliable" in describe_unsmooth(check)


def test_a_mode_absent_at_a_stepped_trim_is_not_reliable():
    def split(f):
        return _longitudinal(phugoid_roots=(-0.05, -0.01)) if f == -0.005 else _longitudinal()

    check = check_smoothness(split(0.0), _stepped(split), "the trim's airspeed")
    assert check.missing == ("phugoid",) and not check.reliable("phugoid") and check.reliable("short period")


def test_the_comparison_marks_the_rows_of_a_mode_whose_reference_is_not_smooth():
    def jumpy(f):
        return _longitudinal(ph=(0.28, 0.0838 if f == 0.0025 else 0.0772))

    linear = jumpy(0.0)
    check = check_smoothness(linear, _stepped(jumpy), "the trim's airspeed")
    phugoid, short = linear.by_name("phugoid"), linear.by_name("short period")
    fits = tuple(ModeFit(name=m.name, kind="oscillatory", eigenvalue_real=m.eigenvalue.real,
                         eigenvalue_imag=abs(m.eigenvalue.imag), omega_n_rad_s=m.omega_n_rad_s, zeta=0.85 * m.zeta,
                         omega_n_std_rad_s=1e-3, zeta_std=1e-3) for m in (phugoid, short))
    estimate = ModeEstimate(axis="longitudinal", modes=fits, inputs=("elevator",), outputs=("alpha",),
                            window_s=(0.0, 10.0), sample_rate_hz=60.0, residual_rms={}, fit_fraction={},
                            diagnostics=())
    comparison = compare_modes([estimate], linear, smoothness=check)
    assert comparison.row(ModeName.PHUGOID, "zeta").reference_reliable is False
    assert comparison.row(ModeName.SHORT_PERIOD, "zeta").reference_reliable is True
    assert any(n.startswith("reference not reliable for phugoid") for n in comparison.notes)
    assert compare_modes([estimate], linear).row(ModeName.PHUGOID, "zeta").reference_reliable is None


def _with_column(model, vt_rate_change):
    """``model`` carrying its airspeed column alone differentiated again: its own, with d(vt)/dt per ft/s
    changed by ``vt_rate_change`` (recorded as the runner records it, ``condition['redifferentiated_columns']``)."""
    k = model.state_index("velocities/vt-fps")
    column = {name: float(model.A[i, k]) for i, name in enumerate(model.state_names)}
    column["velocities/vt-fps"] += vt_rate_change
    return LinearModel(model.A, model.B, model.C, model.D, model.state_names, model.input_names, model.output_names,
                       {"redifferentiated_columns": {"steps": {"velocities/vt-fps": 0.1},
                                                     "columns": {"velocities/vt-fps": column}}})


def test_a_column_that_differentiates_the_same_leaves_the_reference_reliable():
    model = _with_column(_model(), 0.0)
    check = check_columns(model, classify_modes(model))
    assert check.unreliable == () and check.reliable("phugoid") and describe_column(check) == ""
    assert check.value("phugoid", "zeta") == pytest.approx(0.077, rel=1e-6)


def test_a_column_that_moves_the_phugoid_beyond_half_its_limit_makes_it_not_reliable():
    # the stock c172p at 86.82 kt: d(vt)/dt per ft/s -0.0585 in JSBSim's, -0.0517 re-differentiated; the
    # phugoid's damping is mostly that entry (2 zeta omega_n ~ -A[vt, vt]), so +0.0068 moves zeta by ~ -15 %
    model = _with_column(_model(), 0.0068)
    check = check_columns(model, classify_modes(model))
    assert "phugoid zeta" in check.unreliable and not check.reliable("phugoid")
    assert check.reliable("short period")  # a 0.0068 change in d(vt)/dt does not move a 3 rad/s short period
    assert check.differences_percent["phugoid zeta"] < -5.0
    moved = check.moved["velocities/vt-fps"]["velocities/vt-fps"]
    assert "phugoid zeta" in describe_column(check) and moved["redifferentiated"] == pytest.approx(moved["jsbsim"] + 0.0068)
    assert list(check.moved) == ["velocities/vt-fps"] and list(check.moved["velocities/vt-fps"]) == ["velocities/vt-fps"]


def test_no_recorded_column_no_check():
    model = _model()
    assert check_columns(model, classify_modes(model)) is None


def test_the_comparison_shows_the_redifferentiated_value_and_marks_the_moved_mode():
    model = _with_column(_model(), 0.0068)
    linear = classify_modes(model)
    check = check_columns(model, linear)
    phugoid = linear.by_name("phugoid")
    fit = ModeFit(name=phugoid.name, kind="oscillatory", eigenvalue_real=phugoid.eigenvalue.real,
                  eigenvalue_imag=abs(phugoid.eigenvalue.imag), omega_n_rad_s=phugoid.omega_n_rad_s,
                  zeta=phugoid.zeta, omega_n_std_rad_s=1e-3, zeta_std=1e-3)
    estimate = ModeEstimate(axis="longitudinal", modes=(fit,), inputs=("elevator",), outputs=("alpha",),
                            window_s=(0.0, 10.0), sample_rate_hz=60.0, residual_rms={}, fit_fraction={}, diagnostics=())
    row = compare_modes([estimate], linear, column=check).row(ModeName.PHUGOID, "zeta")
    assert row.reference_reliable is False and row.redifferentiated == check.value("phugoid", "zeta")
    # what the reference moves by is a bound on its own error: in the bar the difference is measured in
    assert row.comparison_std == pytest.approx(math.hypot(1e-3, row.redifferentiated - row.linearized))
    assert row.difference_in_std == pytest.approx(0.0, abs=1e-6)  # fitted at the linearized value
    unmoved = _with_column(_model(), 0.0)
    same = compare_modes([estimate], classify_modes(unmoved), column=check_columns(unmoved, classify_modes(unmoved)))
    assert same.row(ModeName.PHUGOID, "zeta").comparison_std == pytest.approx(1e-3)


def test_a_flight_that_drifts_carries_the_stepped_trims_slope_into_the_bar():
    # the smooth family's phugoid omega_n falls as 1/V: at a mean airspeed drift of -0.58 % (the stock 737 at
    # 28000 ft, survey seed 71) the reference moves by +0.58 % of it, and the bar holds that
    linear = _smooth(0.0)
    check = check_smoothness(linear, _stepped(_smooth), "the trim's airspeed")
    assert check.slopes["phugoid omega_n_rad_s"] == pytest.approx(-0.28, rel=1e-3)  # d(0.28 / (1 + f)) / df at 0
    assert check.shift("phugoid", "omega_n_rad_s", -0.0058) == pytest.approx(0.28 * 0.0058, rel=1e-3)
    assert check.shift("phugoid", "omega_n_rad_s", None) is None
    phugoid = linear.by_name("phugoid")
    fit = ModeFit(name=phugoid.name, kind="oscillatory", eigenvalue_real=phugoid.eigenvalue.real,
                  eigenvalue_imag=abs(phugoid.eigenvalue.imag), omega_n_rad_s=phugoid.omega_n_rad_s * 1.0058,
                  zeta=phugoid.zeta, omega_n_std_rad_s=1e-4, zeta_std=1e-4)
    estimate = ModeEstimate(axis="longitudinal", modes=(fit,), inputs=("elevator",), outputs=("alpha",),
                            window_s=(0.0, 10.0), sample_rate_hz=60.0, residual_rms={}, fit_fraction={}, diagnostics=())
    drifted = compare_modes([estimate], linear, smoothness=check, drift_share=-0.0058).row(ModeName.PHUGOID,
                                                                                            "omega_n_rad_s")
    assert drifted.drift_shift == pytest.approx(0.28 * 0.0058, rel=1e-3)
    assert drifted.comparison_std == pytest.approx(math.hypot(1e-4, drifted.drift_shift))
    assert drifted.difference_in_std < 1.1  # the drift's own size: within the bar
    steady = compare_modes([estimate], linear, smoothness=check).row(ModeName.PHUGOID, "omega_n_rad_s")
    assert steady.drift_shift is None and steady.difference_in_std > 10  # 16 bars of 1e-4 off without it
