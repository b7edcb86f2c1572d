"""pythonfmu traps (issue 7, item 6): our three FMUs and two builds of two versions of the
Plant load into one process and run side by side without sharing a module.

pythonfmu runs every FMU's Python in the host's single interpreter: two FMUs that packed a
package under the same name would share (and overwrite) each other's modules. The build
packs each FMU under `adcs_<name>_<source hash>`, so a Plant built from sources that differ
by one comment gets its own package. Each instance must give the same bits interleaved with
the others as it gives alone.
"""
import shutil
import subprocess
import sys
import zipfile

import pytest

from fmu_harness import ROOT, FmuRunner, fmu_path

N = 200
P1 = {}
P2 = {"J_B[1,1]": 0.07, "w0_BI_B_rpm[2]": -1.0}
SENSOR_PARAMS = {"seed": 3}


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    """Two Plant builds from one snapshot of fmus/: as is, and with one more comment line
    in model.py. Built in child processes, so that no FMU package is imported here."""
    tree = tmp_path_factory.mktemp("trees")
    shutil.copytree(ROOT / "fmus", tree / "v1" / "fmus", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(tree / "v1" / "fmus", tree / "v2" / "fmus")
    model = tree / "v2" / "fmus" / "plant" / "model.py"
    model.write_text(model.read_text() + "# variant build (test_interop_isolation)\n")
    for v in ("v1", "v2"):
        subprocess.run([sys.executable, "-m", "fmus.build", "--out", str(tree / v / "out"), "Plant"],
                       cwd=tree / v, check=True, capture_output=True)
    return tree / "v1" / "out" / "Plant.fmu", tree / "v2" / "out" / "Plant.fmu"


def _package(fmu) -> str:
    with zipfile.ZipFile(fmu) as z:
        pkgs = {n.split("/")[1] for n in z.namelist()
                if n.startswith("resources/adcs_") and n.count("/") >= 2}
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


def test_versions_get_distinct_packages_and_guids(plants):
    from fmpy import read_model_description
    a, b = plants
    assert _package(a) != _package(b)
    assert read_model_description(str(a)).guid != read_model_description(str(b)).guid
    names = {_package(p) for p in (a, fmu_path("Sensors"), fmu_path("AdcsFsw"))}
    assert len(names) == 3


def test_all_load_together_and_do_not_interfere(plants):
    v1, v2 = plants
    refs = {"A": _solo(v1, P1), "B": _solo(v2, P2),
            "S": _solo(fmu_path("Sensors"), SENSOR_PARAMS), "F": _solo(fmu_path("AdcsFsw"), {})}
    assert refs["A"] != refs["B"]
    runners = {"A": FmuRunner(v1, P1, instance_name="plant_v1_a"),
               "A2": FmuRunner(v1, P2, instance_name="plant_v1_b"),
               "B": FmuRunner(v2, P2, instance_name="plant_v2"),
               "S": FmuRunner(fmu_path("Sensors"), SENSOR_PARAMS, instance_name="sensors"),
               "F": FmuRunner(fmu_path("AdcsFsw"), {}, instance_name="fsw")}
    rows = {k: [] for k in runners}
    try:
        for _ in range(N):
            for k, r in runners.items():
                r.step(0.1)
                rows[k].append(_outputs(r))
    finally:
        for r in runners.values():
            r.close()
    # both Plant versions' packages live side by side in this very interpreter
    assert {_package(v1), _package(v2)} <= set(sys.modules)
    assert rows["A"] == refs["A"]
    assert rows["B"] == refs["B"]
    assert rows["A2"] == refs["B"]      # same model and parameters, other build: same bits
    assert rows["S"] == refs["S"]
    assert rows["F"] == refs["F"]
