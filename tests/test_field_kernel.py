"""The geomagnetic synthesis' compiled recursion (fmus/common/field_kernel.c) against the Python
loop it stands in for: the same bits (==) at random positions and dates for every degree,
after pickling, and switched off by ADCS_KERNELS=off."""
from __future__ import annotations

import pickle
import random

import pytest

from fmus.common.geomagnetic import MAX_DEGREE, FieldModel


def _models(use_kernel, degree):
    use_kernel(True)
    fast = FieldModel(0, degree)
    use_kernel(False)
    slow = FieldModel(0, degree)
    assert fast._vw is not None and slow._vw is None
    return fast, slow


@pytest.mark.parametrize("degree", range(1, MAX_DEGREE + 1))
def test_field_kernel_bit_identical(use_kernel, degree):
    fast, slow = _models(use_kernel, degree)
    rng = random.Random(degree)
    for _ in range(500):
        r = [rng.uniform(-3e7, 3e7) for _ in range(3)]
        year = rng.uniform(1965.0, 2029.9)
        assert fast.field_ecef(r, year) == slow.field_ecef(r, year)
        jd = 2451545.0 + rng.uniform(-9000.0, 10000.0)
        assert fast.field_I(r, jd) == slow.field_I(r, jd)


def test_field_kernel_survives_pickling(use_kernel):
    fast, slow = _models(use_kernel, MAX_DEGREE)
    use_kernel(True)
    restored = pickle.loads(pickle.dumps(fast))
    assert restored._vw is not None
    r = (6.9e6, -1.2e6, 2.4e6)
    assert restored.field_ecef(r, 2026.4) == slow.field_ecef(r, 2026.4)


def test_unloadable_kernel_falls_back_to_python(tmp_path, monkeypatch):
    """A kernel file this host cannot load (here: not an ELF object) leaves the Python code."""
    from fmus.common import kernels
    (tmp_path / "no_such_kernel_abc.so").write_bytes(b"not a shared object")
    monkeypatch.setenv("ADCS_KERNEL_DIR", str(tmp_path))
    monkeypatch.setenv("ADCS_KERNELS", "on")
    assert kernels.load("no_such_kernel_abc") is None
