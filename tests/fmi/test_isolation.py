"""Several FMUs and two builds of two versions of the Plant in one process, side by side, as
native FMUs and as the Python flavour, without sharing anything.

Native: each build's binary is its own library (fmpy loads each unzipped copy), with no global
state; a Plant built from sources that differ by one comment has another GUID. Python flavour:
pythonfmu runs every FMU's Python in the host's single interpreter, so two FMUs that packed a
package under the same name would share (and overwrite) each other's modules; the build packs
each under `adcs_<name>_<source hash>`. Each instance must give the same bits interleaved with
the others as it gives alone.
"""
import shutil
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description

from support.fmu_harness import ROOT, FmuRunner

N = 200
P1 = {}
P2 = {"J_B[1,1]": 0.07, "w0_BI_B_rpm[2]": -1.0}
SENSOR_PARAMS = {"seed": 3}
FLAVOURS = {"native": ROOT / "build" / "fmus", "python": ROOT / "build" / "fmus" / "python"}


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    """Two Plant builds from one snapshot of fmus/: as is, and with one more comment line in
    plant.c. Built in child processes from the snapshots."""
    tree = tmp_path_factory.mktemp("trees")
    shutil.copytree(ROOT / "fmus", tree / "v1" / "fmus", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(tree / "v1" / "fmus", tree / "v2" / "fmus")
    model = tree / "v2" / "fmus" / "plant" / "plant.c"
    model.write_text(model.read_text() + "/* variant build (tests/fmi/test_isolation.py) */\n")
    for v in ("v1", "v2"):
        subprocess.run([sys.executable, "-m", "fmus.build", "--out", str(tree / v / "out"), "Plant"],
                       cwd=tree / v, check=True, capture_output=True)
    return {"native": (tree / "v1" / "out" / "Plant.fmu", tree / "v2" / "out" / "Plant.fmu"),
            "python": (tree / "v1" / "out" / "python" / "Plant.fmu", tree / "v2" / "out" / "python" / "Plant.fmu")}


def _package(fmu) -> str:
    with zipfile.ZipFile(fmu) as z:
        pkgs = {n.split("/")[1] for n in z.namelist() if n.startswith("resources/adcs_") and n.count("/") >= 2}
    assert len(pkgs) == 1, pkgs
    return pkgs.pop()


def _outputs(r):
    return tuple(r.slave.getReal([v.valueReference for v in r.md.modelVariables
                                  if v.causality == "output" and v.type == "Real"]))


def _solo(fmu, params):
    with FmuRunner(fmu, params) as r:
        rows = []
        for _ in range(N):
            r.step(0.1)
            rows.append(_outputs(r))
    return rows


def test_versions_get_distinct_guids_and_packages(plants):
    for flavour, (a, b) in plants.items():
        assert read_model_description(str(a)).guid != read_model_description(str(b)).guid
    a, b = plants["python"]
    assert _package(a) != _package(b)
    others = FLAVOURS["python"]
    assert len({_package(p) for p in (a, others / "Sensors.fmu", others / "AdcsFsw.fmu")}) == 3


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_all_load_together_and_do_not_interfere(plants, flavour):
    v1, v2 = plants[flavour]
    sensors, fsw = FLAVOURS[flavour] / "Sensors.fmu", FLAVOURS[flavour] / "AdcsFsw.fmu"
    refs = {"A": _solo(v1, P1), "B": _solo(v2, P2), "S": _solo(sensors, SENSOR_PARAMS), "F": _solo(fsw, {})}
    assert refs["A"] != refs["B"]
    runners = {"A": FmuRunner(v1, P1, instance_name="plant_v1_a"),
               "A2": FmuRunner(v1, P2, instance_name="plant_v1_b"),
               "B": FmuRunner(v2, P2, instance_name="plant_v2"),
               "S": FmuRunner(sensors, SENSOR_PARAMS, instance_name="sensors"),
               "F": FmuRunner(fsw, {}, instance_name="fsw")}
    rows = {k: [] for k in runners}
    try:
        for _ in range(N):
            for k, r in runners.items():
                r.step(0.1)
                rows[k].append(_outputs(r))
    finally:
        for r in runners.values():
            r.close()
    if flavour == "python":   # both Plant versions' packages live side by side in this interpreter
        assert {_package(v1), _package(v2)} <= set(sys.modules)
    assert rows["A"] == refs["A"]
    assert rows["B"] == refs["B"]
    assert rows["A2"] == refs["B"]      # same model and parameters, other build: same bits
    assert rows["S"] == refs["S"]
    assert rows["F"] == refs["F"]
