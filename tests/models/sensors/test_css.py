"""Coarse sun sensors of the Sensors core, noise off: cosine law, faces turned away, umbra,
illumination fraction, field-of-view cut-off, tilted normals (seed 001 eq. 21)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from support.sensors import SensorsCore

FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def currents(sun, illumination=1.0, **params) -> np.ndarray:
    s = SensorsCore({"css_noise": 0.0, **params}, inputs={"sun_B": tuple(sun), "illumination": illumination})
    s.step(0.1)
    return np.array(s.read("css_I")["css_I"])


def direction(az_deg, el_deg):
    az, el = math.radians(az_deg), math.radians(el_deg)
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


@pytest.mark.parametrize("az, el", [(0, 0), (30, 20), (-135, 50), (100, -70), (210, -10)])
def test_cosine_law_and_faces_turned_away(az, el):
    s = direction(az, el)
    i = currents(s)
    expected = np.maximum(FACES @ s, 0.0)
    assert np.allclose(i, expected, rtol=0, atol=2e-16)
    assert np.all(i[FACES @ s <= 0.0] == 0.0)


@pytest.mark.parametrize("a", [0.0, 0.25, 0.5, 1.0])
def test_scales_with_illumination_and_zero_in_umbra(a):
    s = direction(40, 25)
    i = currents(s, a)
    assert np.allclose(i, a * np.maximum(FACES @ s, 0.0), rtol=0, atol=2e-16)
    if a == 0.0:
        assert np.all(i == 0.0)


def test_umbra_reads_zero_with_noise_on():
    """The noise is multiplicative: no current without light, whatever tau."""
    s = SensorsCore({"css_noise": 0.5}, inputs={"sun_B": tuple(direction(10, 10)), "illumination": 0.0})
    for _ in range(50):
        s.step(0.1)
        assert s.read("css_I")["css_I"] == [0.0] * 6


@pytest.mark.parametrize("fov", [30.0, 60.0, 85.0])
@pytest.mark.parametrize("margin", [0.5, -0.5, 0.001, -0.001])
def test_field_of_view_cut_off(fov, margin):
    """Sun `margin` deg inside (+) or outside (-) the +z cell's half angle (0.001 deg: the
    cut-off is c >= cos(fov) to ~1e-5 in c)."""
    s = direction(0, 90 - fov + margin)
    i = currents(s, css_fov_deg=fov)
    c = FACES @ s
    in_fov = (c > 0.0) & (np.degrees(np.arccos(np.clip(c, -1, 1))) <= fov)
    assert in_fov[4] == (margin > 0)
    assert np.allclose(i, np.where(in_fov, c, 0.0), rtol=0, atol=2e-16)


def test_fov_above_90_deg_keeps_the_cosine_law():
    s = direction(120, -30)
    assert np.array_equal(currents(s, css_fov_deg=180.0), currents(s, css_fov_deg=90.0))


def test_tilted_normals():
    """Pyramid normals 30 deg off +z: I_j = max(0, n_j . s), n_j from the parameter."""
    tilt = math.radians(30.0)
    normals = [(math.sin(tilt) * math.cos(a), math.sin(tilt) * math.sin(a), math.cos(tilt))
               for a in np.radians([0, 60, 120, 180, 240, 300])]
    s = direction(75, 40)
    i = currents(s, css_normals_B=tuple(normals))
    assert np.allclose(i, np.maximum(np.array(normals) @ s, 0.0), rtol=0, atol=2e-16)
