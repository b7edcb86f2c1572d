"""The vendor-style IdealSensors FMU (C in support/vendor/ideal_sensors), built by
tools/build_vendor_fmu.py."""
import importlib.util

from support import ROOT


def load_vendor_tool():
    spec = importlib.util.spec_from_file_location("build_vendor_fmu", ROOT / "tools" / "build_vendor_fmu.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
