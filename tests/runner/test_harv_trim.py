"""The F-18/HARV model trims at the book's Trim States 1 and 2 (section 2.7.2) at the altitudes chosen."""

from __future__ import annotations

import math

import pytest

from sortie.runner.flight.fdm import create_fdm
from sortie.runner.flight.trim import (
    THRUST_SCALE_PROPERTY,
    TrimMode,
    resolve_aircraft,
    start_engines,
    trim_aircraft,
    trim_fdm,
)

pytestmark = pytest.mark.jsbsim

# (Mach, altitude [ft] chosen so that alpha is the book's, book alpha [rad], book delta_e [rad], book eta,
#  eta measured here, the thrust factor that gives the book's eta)
TRIM_STATES = {
    "TS1": (0.206, 2110.0, 0.3, -0.0522, 0.54, 0.7685, 1.423),
    "TS2": (0.6, 820.0, 0.035, 0.006, 0.38, 0.5158, 1.357),
}


@pytest.mark.parametrize("state", TRIM_STATES)
def test_trim_at_the_books_trim_states(state):
    mach, altitude_ft, alpha_rad, elevator_rad, _, eta, _ = TRIM_STATES[state]
    result = trim_aircraft("f18-harv", mach, altitude_ft)
    assert math.radians(result.state["alpha_deg"]) == pytest.approx(alpha_rad, abs=2e-4)
    assert result.state["theta_deg"] == pytest.approx(result.state["alpha_deg"], abs=1e-9)  # level
    # elevator within 0.11 deg of the book's (the table gives -3.10 and +0.340 deg)
    assert result.surfaces["fcs/elevator-pos-deg"] == pytest.approx(math.degrees(elevator_rad), abs=0.12)
    # the book's thrust law balances only about 1/1.4 of this model's drag: eta is higher than the book's
    assert result.commands["fcs/throttle-cmd-norm"] == pytest.approx(eta, abs=5e-4)


def test_alpha_at_trim_state_1_fixes_the_altitude():
    low, high = (trim_aircraft("f18-harv", 0.206, h).state["alpha_deg"] for h in (1900.0, 2300.0))
    assert low < math.degrees(0.3) < high  # alpha rises with altitude, about 1.2 deg per 1000 ft
    assert 1.1e-3 < (high - low) / 400.0 < 1.3e-3


@pytest.mark.parametrize("state", TRIM_STATES)
def test_thrust_factor_reproduces_the_books_throttle(state):
    mach, altitude_ft, _, _, book_eta, _, factor = TRIM_STATES[state]
    fdm = create_fdm(resolve_aircraft("f18-harv"))
    fdm["ic/h-sl-ft"], fdm["ic/mach"], fdm[THRUST_SCALE_PROPERTY] = altitude_ft, mach, factor
    start_engines(fdm)
    fdm.run_ic()
    assert trim_fdm(fdm, TrimMode.FULL, "f18-harv", state).commands["fcs/throttle-cmd-norm"] == pytest.approx(
        book_eta, abs=1e-3)
