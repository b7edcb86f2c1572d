"""The pytest plugin (issue 19, item 3), through pytester: the example test files of the docs
run against a vendor sensors FMU (IdealSensors) and our flight software, and the plugin loads
from its pytest11 entry point."""
import re
import tomllib

from support.fmu_harness import ROOT, fmu_path

pytest_plugins = ["pytester"]
EXAMPLES = ROOT / "docs" / "examples"
PLUGIN = "orchestration.testbench.pytest_plugin"


def _example(pytester, name: str, fmu) -> None:
    """The example file with its FMU = "..." line pointing at `fmu`."""
    text = (EXAMPLES / name).read_text()
    line = re.search(r'^FMU = ".*"$', text, re.M)[0]
    pytester.makepyfile(**{name.removesuffix(".py"): text.replace(line, f"FMU = {str(fmu)!r}")})


def test_the_sensors_example_on_a_vendor_fmu(pytester, ideal_sensors):
    _example(pytester, "test_vendor_sensors.py", ideal_sensors)
    result = pytester.runpytest("-p", PLUGIN)
    result.assert_outcomes(passed=2, failed=3)
    _passed, _skipped, failed = result.reprec.listoutcomes()
    assert [r.nodeid.split("::")[-1] for r in failed] == [
        "test_follows_our_reference_trace", "test_nan_inputs_give_fmi2error",
        "test_calls_in_the_wrong_order_are_refused"]
    result.stdout.fnmatch_lines(["*gyro_w_B[[]1] error sigma: error sigma 0 rad/s, declared 2.42e-05 rad/s: "
                                 "the output carries no noise*",
                                 "*NaN on w_BI_B[[]1]: fmi2SetReal fmi2OK, fmi2DoStep fmi2OK: the NaN was accepted*",
                                 "*fmi2ExitInitializationMode before fmi2EnterInitializationMode: accepted (fmi2OK)*"])


def test_the_flight_software_example_on_ours(pytester):
    """Every level passes on our native flight software, the FMI error behaviour included."""
    _example(pytester, "test_flight_software.py", fmu_path("AdcsFsw"))
    result = pytester.runpytest("-p", PLUGIN)
    result.assert_outcomes(passed=7)


def test_the_entry_point_loads_the_plugin(pytester, monkeypatch):
    """Installed, the package's pytest11 entry point brings the fixtures without -p (a
    dist-info with the pyproject's entry point stands in for the installation), and -p
    stays harmless."""
    points = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]["pytest11"]
    assert points == {PLUGIN: PLUGIN}
    site = pytester.mkdir("site")
    info = site / "cubesat_adcs_fmus-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: cubesat-adcs-fmus\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text(f"[pytest11]\n{PLUGIN} = {PLUGIN}\n")
    monkeypatch.setenv("PYTHONPATH", f"{site}:{ROOT}")
    pytester.makepyfile(test_fixtures="""
        from orchestration.engine.fmu_driver import FmuDriver

        def test_fixtures(adcs_fmu, adcs_trace):
            fmu = adcs_fmu(%r, values={"illumination": 0.0})
            fmu.step(0.1)
            assert isinstance(fmu, FmuDriver) and fmu.get("css_I") == [0.0] * 6
            assert callable(adcs_trace)
        """ % str(fmu_path("Sensors")))
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
    pytester.runpytest_subprocess("-p", PLUGIN).assert_outcomes(passed=1)
