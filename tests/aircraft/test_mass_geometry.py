"""Mass, inertia and geometry read back from JSBSim equal the source tables."""

from __future__ import annotations

import pytest
from numpy.testing import assert_allclose

pytestmark = pytest.mark.jsbsim  # every test here loads or flies a JSBSim model

KG_PER_SLUG = 14.59390293720636
M_PER_FT = 0.3048
KG_M2_PER_SLUG_FT2 = KG_PER_SLUG * M_PER_FT**2

TABLES = {  # Tables 2.1 and 2.5, SI as printed
    "f18": {"mass": 15118.35, "b": 11.405, "c": 3.511, "S": 37.16, "Ixx": 31181.88, "Iyy": 205113.07, "Izz": 230400.22},
    "pss": {"mass": 2718.0, "b": 11.0, "c": 1.829, "S": 20.07, "Ixx": 2304.9, "Iyy": 16809.0, "Izz": 18436.0},
}


@pytest.mark.parametrize("aircraft", sorted(TABLES))
def test_mass_inertia_geometry_read_back(make_fdm, aircraft):
    table = TABLES[aircraft]
    fdm = make_fdm(aircraft)
    fdm.run_ic()
    # JSBSim stores slugs, ft and slug*ft^2 and its conversion factors are rounded: measured
    # 1.4e-8 relative for mass (lb -> slug with its g), 3e-9 for lengths and areas; inertia is
    # written in slug*ft^2 by the builder, so it comes back to rounding.
    assert_allclose(fdm["inertia/mass-slugs"] * KG_PER_SLUG, table["mass"], rtol=5e-8)
    assert_allclose(fdm["metrics/bw-ft"] * M_PER_FT, table["b"], rtol=1e-8)
    assert_allclose(fdm["metrics/cbarw-ft"] * M_PER_FT, table["c"], rtol=1e-8)
    assert_allclose(fdm["metrics/Sw-sqft"] * M_PER_FT**2, table["S"], rtol=1e-8)
    for axis in ("xx", "yy", "zz"):
        assert_allclose(fdm[f"inertia/i{axis}-slugs_ft2"] * KG_M2_PER_SLUG_FT2, table[f"I{axis}"], rtol=1e-9)
    assert fdm["inertia/ixz-slugs_ft2"] == 0.0


def test_f18_full_thrust_is_table_2_1_at_sea_level(make_fdm):
    fdm = make_fdm("f18")
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"] = 0.0, 300.0
    fdm.run_ic()
    fdm["fcs/throttle-cmd-norm"] = 1.0
    fdm.run()
    newtons = fdm["propulsion/engine/thrust-lbs"] * 4.4482216152605
    assert_allclose(newtons, 49817.6 * fdm["atmosphere/sigma"], rtol=1e-9)
    assert_allclose(fdm["atmosphere/sigma"], 1.0, rtol=1e-6)


def test_f18_thrust_scales_with_density_and_throttle(make_fdm):
    fdm = make_fdm("f18")
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"] = 15000.0, 400.0
    fdm.run_ic()
    fdm["fcs/throttle-cmd-norm"] = 0.4
    fdm.run()
    sigma = fdm["atmosphere/sigma"]
    assert_allclose(sigma, 0.62920, rtol=1e-3)  # ISA density ratio at 15 000 ft
    assert_allclose(fdm["propulsion/engine/thrust-lbs"] * 4.4482216152605, sigma * 0.4 * 49817.6, rtol=1e-6)
