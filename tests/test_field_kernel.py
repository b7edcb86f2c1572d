"""The environment models in C (fmus/common/env_kernel.h, through field_kernel.c and a test
probe) against the Python they stand in for: the same bits (compared as float.hex, so that
-0.0 and 0.0 differ too) for the IGRF field at random positions and dates across the model's
years, segment boundaries included, for the time scales, frames, sun, density and gravity on
random inputs; the year-out-of-range report; after pickling, and switched off by
ADCS_KERNELS=off."""
from __future__ import annotations

import ctypes
import math
import pickle
import random
from ctypes import c_double, c_int, c_void_p
from pathlib import Path

import pytest

from fmus.common import atmosphere, frames, orbit, sun, timescales
from fmus.common.geomagnetic import EPOCHS, MAX_DEGREE, YEAR_MAX, YEAR_MIN, FieldModel
from fmus.native.loader import kernel_binary

PROBE = Path(__file__).resolve().parent / "native" / "env_probe.c"
JD_MIN = timescales._jd_midnight(int(YEAR_MIN), 1, 1)
JD_MAX = timescales._jd_midnight(int(YEAR_MAX), 1, 1)


def _hex(x):
    """x with every float as its hex text (tuples and lists recursively)."""
    if isinstance(x, (tuple, list)):
        return [_hex(v) for v in x]
    return float(x).hex()


def _models(use_kernel, degree):
    use_kernel(True)
    fast = FieldModel(0, degree)
    use_kernel(False)
    slow = FieldModel(0, degree)
    assert fast._c_I is not None and slow._c_I is None
    return fast, slow


def _boundary_dates():
    """Julian dates at and next to each table epoch's first instant (where the segment changes)
    and the ends of the accepted range."""
    out = []
    for epoch in (*EPOCHS, YEAR_MAX):
        jd = timescales._jd_midnight(int(epoch), 1, 1)
        out += [math.nextafter(jd, -math.inf), jd, math.nextafter(jd, math.inf), jd + 1e-6, jd - 1e-6]
    return [jd for jd in out if JD_MIN <= jd <= JD_MAX]


def _position(rng):
    """Random positions from LEO to beyond GEO, the poles' axis included."""
    if rng.random() < 0.05:
        return (0.0, 0.0, rng.choice((-1.0, 1.0)) * rng.uniform(6.6e6, 4.3e7))
    rn = rng.uniform(6.6e6, 4.3e7)
    u = [rng.gauss(0.0, 1.0) for _ in range(3)]
    s = math.sqrt(sum(x * x for x in u))
    return tuple(rn * x / s for x in u)


@pytest.mark.parametrize("degree", range(1, MAX_DEGREE + 1))
def test_field_kernel_bit_identical(use_kernel, degree):
    fast, slow = _models(use_kernel, degree)
    rng = random.Random(degree)
    for _ in range(300):
        r = _position(rng)
        year = rng.uniform(YEAR_MIN, YEAR_MAX)
        assert _hex(fast.field_ecef(r, year)) == _hex(slow.field_ecef(r, year))
        jd = rng.uniform(JD_MIN, JD_MAX)
        assert _hex(fast.field_I(r, jd)) == _hex(slow.field_I(r, jd))


@pytest.mark.parametrize("degree", (1, 2, 8, 13))
def test_field_I_bit_identical_across_the_range_and_segment_boundaries(use_kernel, degree):
    fast, slow = _models(use_kernel, degree)
    rng = random.Random(100 + degree)
    dates = _boundary_dates() * 10 + [rng.uniform(JD_MIN, JD_MAX) for _ in range(3000)]
    for jd in dates:
        r = _position(rng)
        assert _hex(fast.field_I(r, jd)) == _hex(slow.field_I(r, jd)), (r, jd)
    years = [y for e in (*EPOCHS, YEAR_MAX) for y in (math.nextafter(e, -math.inf), e, math.nextafter(e, math.inf))]
    for year in [y for y in years if YEAR_MIN <= y <= YEAR_MAX]:
        r = _position(rng)
        assert _hex(fast.field_ecef(r, year)) == _hex(slow.field_ecef(r, year)), (r, year)


def test_year_out_of_range_reported_and_raised_by_the_python(use_kernel):
    fast, slow = _models(use_kernel, 13)
    r = (6.9e6, -1.2e6, 2.4e6)
    for jd in (math.nextafter(JD_MIN, -math.inf), math.nextafter(JD_MAX, math.inf), 2e6, 3e6, 1e13, -1e13):
        assert fast._c_I(*r, jd) == 1
        with pytest.raises(ValueError) as a:
            fast.field_I(r, jd)
        with pytest.raises(ValueError) as b:
            slow.field_I(r, jd)
        assert str(a.value) == str(b.value) and "outside the IGRF-14 range" in str(a.value)
    for year in (math.nextafter(YEAR_MIN, -math.inf), math.nextafter(YEAR_MAX, math.inf), math.nan):
        assert fast._c_ecef(*r, year) == 1
        with pytest.raises(ValueError) as a:
            fast.field_ecef(r, year)
        with pytest.raises(ValueError) as b:
            slow.field_ecef(r, year)
        assert str(a.value) == str(b.value)
    # a NaN date: the C declines, the Python raises what it raises
    assert fast._c_I(*r, math.nan) == 1
    with pytest.raises(ValueError):
        fast.field_I(r, math.nan)


def test_weighted_sum_is_sequential():
    """FieldModel._weighted sums each row left to right from its first product (the order the
    C reproduces), not in BLAS's order."""
    import numpy as np
    rng = np.random.default_rng(5)
    w, vw = rng.standard_normal((6, 240)), rng.standard_normal(240) * 1e3
    rows = []
    for row in w:
        acc = row[0] * vw[0]
        for a, b in zip(row[1:], vw[1:]):
            acc = acc + a * b
        rows.append(acc)
    bx, by, bz = FieldModel._weighted(w, vw, 0.25)
    assert [bx, by, bz] == [rows[0] + 0.25 * rows[3], rows[1] + 0.25 * rows[4], rows[2] + 0.25 * rows[5]]
    # a -0.0 first product stays -0.0 (cumsum starts from it, not from 0.0 + it)
    z = np.zeros((6, 1))
    assert math.copysign(1.0, FieldModel._weighted(z, np.array([-1.0]), 0.0)[0]) == -1.0


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    path = tmp_path_factory.mktemp("probe") / "env_probe.so"
    path.write_bytes(kernel_binary(PROBE))
    lib = ctypes.CDLL(str(path))
    for name in ("decimal_year", "gmst", "centuries_tt", "density"):
        fn = getattr(lib, f"probe_{name}")
        fn.argtypes, fn.restype = (c_double,), c_double
    for name in ("eci_to_ecef", "sun_position_I", "sun_direction_I"):
        getattr(lib, f"probe_{name}").argtypes = (c_double, c_void_p)
    lib.probe_gravity_accel.argtypes = (c_void_p, c_int, c_void_p)
    return lib


def _vector(fn, *args, n=3):
    out = (c_double * n)()
    fn(*args, out)
    return list(out)


def test_time_scales_and_frames_bit_identical(probe):
    rng = random.Random(11)
    # random dates, calendar-year ends (the decimal year's jumps) and GMST's day boundaries
    dates = [rng.uniform(JD_MIN - 3e4, JD_MAX + 3e4) for _ in range(3000)]
    for y in range(1899, 2037):
        jd = timescales._jd_midnight(y, 1, 1)
        dates += [math.nextafter(jd, -math.inf), jd, math.nextafter(jd, math.inf)]
    dates += [timescales.JD_J2000 + k + d for k in range(-5, 5) for d in (0.0, 5e-10, -5e-10)]
    for jd in dates:
        assert probe.probe_decimal_year(jd).hex() == timescales.decimal_year(jd).hex(), jd
        assert probe.probe_gmst(jd).hex() == timescales.gmst(jd).hex(), jd
        assert probe.probe_centuries_tt(jd).hex() == timescales.centuries_tt(jd).hex(), jd
        c_ei = [x for row in frames.eci_to_ecef(jd) for x in row]
        assert _hex(_vector(probe.probe_eci_to_ecef, jd, n=9)) == _hex(c_ei), jd


def test_sun_density_gravity_bit_identical(probe):
    rng = random.Random(12)
    for _ in range(3000):
        jd = rng.uniform(JD_MIN - 3e4, JD_MAX + 3e4)
        assert _hex(_vector(probe.probe_sun_position_I, jd)) == _hex(sun.sun_position_I(jd))
        assert _hex(_vector(probe.probe_sun_direction_I, jd)) == _hex(sun.sun_direction_I(jd))
    heights = [rng.uniform(-5e4, 2e6) for _ in range(3000)]
    heights += [1e3 * row[0] for row in atmosphere.TABLE] + [-0.0, 1e7, math.nextafter(25e3, 0.0)]
    for h in heights:
        assert probe.probe_density(h).hex() == atmosphere.density(h).hex(), h
    assert math.isnan(probe.probe_density(math.nan)) and math.isnan(atmosphere.density(math.nan))
    for _ in range(3000):
        r = _position(rng)
        for j2 in (False, True):
            a = _vector(probe.probe_gravity_accel, (c_double * 3)(*r), int(j2))
            assert _hex(a) == _hex(orbit.gravity_accel(r, j2))


def test_field_kernel_survives_pickling(use_kernel):
    fast, slow = _models(use_kernel, MAX_DEGREE)
    use_kernel(True)
    restored = pickle.loads(pickle.dumps(fast))
    assert restored._c_I is not None
    r = (6.9e6, -1.2e6, 2.4e6)
    assert _hex(restored.field_ecef(r, 2026.4)) == _hex(slow.field_ecef(r, 2026.4))
    assert _hex(restored.field_I(r, 2461000.3)) == _hex(slow.field_I(r, 2461000.3))


def test_unloadable_kernel_falls_back_to_python(tmp_path, monkeypatch):
    """A kernel file this host cannot load (here: not an ELF object) leaves the Python code."""
    from fmus.common import kernels
    (tmp_path / "no_such_kernel_abc.so").write_bytes(b"not a shared object")
    monkeypatch.setenv("ADCS_KERNEL_DIR", str(tmp_path))
    monkeypatch.setenv("ADCS_KERNELS", "on")
    assert kernels.load("no_such_kernel_abc") is None


def test_a_kernel_is_found_beside_a_live_instance(kernel_dir, tmp_path, monkeypatch):
    """An FMU package is imported from its first instance's unzip directory; when that is gone
    the kernels are found beside a later instance (kernels.add_instance, called by the adapter),
    and a kernel loaded once stays, also through a spell of ADCS_KERNELS=off."""
    import shutil
    from fmus.common import kernels
    monkeypatch.delenv("ADCS_KERNEL_DIR", raising=False)
    monkeypatch.setattr(kernels, "_loaded", {})
    monkeypatch.setattr(kernels, "_instances", [])
    monkeypatch.setenv("ADCS_KERNELS", "on")
    assert kernels.load("field_kernel") is None
    live = tmp_path / "unzip" / "binaries" / "linux64"
    live.mkdir(parents=True)
    shutil.copy(kernel_dir / "field_kernel.so", live)
    kernels.add_instance(str(tmp_path / "unzip" / "resources"))
    monkeypatch.setenv("ADCS_KERNELS", "off")
    assert kernels.load("field_kernel") is None
    shutil.rmtree(tmp_path / "unzip")
    monkeypatch.setenv("ADCS_KERNELS", "on")
    assert kernels.load("field_kernel") is not None
