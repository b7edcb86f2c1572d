"""The IGRF-14 coefficients compiled into fmus/common/geomagnetic.c (igrf14_table.h) are what
fmus/common/data/make_igrf_table.py writes from the public table data/IGRF14.shc."""
import importlib.util

from support import ROOT

DATA = ROOT / "fmus" / "common" / "data"


def test_generated_table_is_current():
    spec = importlib.util.spec_from_file_location("make_igrf_table", DATA / "make_igrf_table.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert gen.OUT.read_text() == gen.header(), "run fmus/common/data/make_igrf_table.py"
