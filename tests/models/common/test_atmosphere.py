"""Exponential atmosphere (fmus/common/atmosphere.c, Vallado Table 8-4): table values,
band-to-band continuity (which catches a mistyped rho0 or H), and a sanity comparison with the
US Standard Atmosphere 1976."""
import math

import pytest

from support.common import C as atm

# the table's base altitudes (km), Vallado Table 8-4
BASES_KM = (0, 25, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 180, 200, 250, 300, 350, 400,
            450, 500, 600, 700, 800, 900, 1000)


@pytest.mark.parametrize("h_km,rho", [(0.0, 1.225), (100.0, 5.297e-7), (400.0, 3.725e-12),
                                      (630.0 - 30.0, 1.454e-13), (1000.0, 3.019e-15)])
def test_table_base_values(h_km, rho):
    assert atm.density(h_km * 1e3) == pytest.approx(rho, rel=1e-12)


def test_interpolation_inside_a_band():
    # 630 km: band 600-700, rho = 1.454e-13 exp(-30/71.835)
    assert atm.density(630e3) == pytest.approx(1.454e-13 * math.exp(-30.0 / 71.835), rel=1e-12)
    assert atm.density(1200e3) == pytest.approx(3.019e-15 * math.exp(-200.0 / 268.0), rel=1e-12)


def test_bands_join_continuously():
    """Each band's exponential, carried to the next base altitude (1 mm below it), lands on
    the next rho0: Vallado's table is built that way (to < 0.15 %, worst at 25 km). A typo in
    any rho0 or H breaks this by far more."""
    for h1 in BASES_KM[1:]:
        assert atm.density(h1 * 1e3 - 1e-3) == pytest.approx(atm.density(h1 * 1e3), rel=2e-3), h1


def test_monotonic_decrease():
    rho = [atm.density(h * 1e3) for h in range(0, 1500, 5)]
    assert all(b < a for a, b in zip(rho, rho[1:]))


def test_below_sea_level_and_nan_use_the_end_bands():
    assert atm.density(-1e3) == pytest.approx(1.225 * math.exp(1.0 / 7.249), rel=1e-12)
    assert math.isnan(atm.density(float("nan")))


@pytest.mark.parametrize("h_km,ussa76", [(100.0, 5.604e-7), (200.0, 2.541e-10), (300.0, 1.916e-11),
                                         (400.0, 2.803e-12), (500.0, 5.215e-13), (700.0, 3.070e-14),
                                         (1000.0, 3.561e-15)])
def test_same_order_as_us_standard_atmosphere_1976(h_km, ussa76):
    # CIRA-72 (the table) and USSA-76 are different mean thermospheres: within -30 % .. +50 %
    assert 0.7 < atm.density(h_km * 1e3) / ussa76 < 1.5
