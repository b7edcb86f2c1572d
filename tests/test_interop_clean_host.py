"""A clean host (issue 7, item 2): the FMUs need only Python and numpy.

A fresh virtual environment (no system site-packages) gets numpy, fmpy and the two
packages fmpy itself imports (lxml, attrs), nothing else: no pythonfmu, no scipy, not this
project. There fmpy.simulate_fmu runs each FMU for a few steps; pythonfmu must come from
the FMU's own resources, and the results must be bit-identical to the same runs here.
Wheels come from build/wheelhouse, filled once from the package index.
"""
import importlib.metadata as md
import json
import subprocess
import sys
import venv

import pytest

from fmu_harness import ROOT, fmu_path

WHEELHOUSE = ROOT / "build" / "wheelhouse"
PACKAGES = [f"{p}=={md.version(p)}" for p in ("numpy", "fmpy", "lxml", "attrs")]
FMUS = ["Plant", "Sensors", "AdcsFsw"]
STOP, STEP = 0.5, 0.1

SCRIPT = r"""
import json, sys
from fmpy import simulate_fmu
out = {}
for path in sys.argv[1:]:
    res = simulate_fmu(path, stop_time=%r, output_interval=%r)
    out[path] = [[float(x) for x in row] for row in res]
out["modules"] = {m: getattr(sys.modules[m], "__file__", None) for m in ("pythonfmu", "scipy", "fmus") if m in sys.modules}
json.dump(out, sys.stdout)
""" % (STOP, STEP)


def _wheels():
    have = {w.name.split("-")[0].lower() + "==" + w.name.split("-")[1] for w in WHEELHOUSE.glob("*.whl")}
    if all(p.lower() in have for p in PACKAGES):
        return
    WHEELHOUSE.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
                           "--only-binary=:all:", "-d", str(WHEELHOUSE), *PACKAGES],
                          capture_output=True, text=True)
    if proc.returncode:
        pytest.skip(f"no wheels for {PACKAGES} and the package index is unreachable: {proc.stderr[-300:]}")


@pytest.fixture(scope="module")
def clean_python(tmp_path_factory):
    _wheels()
    env_dir = tmp_path_factory.mktemp("clean_host") / "venv"
    venv.EnvBuilder(with_pip=True, system_site_packages=False).create(env_dir)
    py = env_dir / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--no-index", "--no-deps",
                    "--find-links", str(WHEELHOUSE), *PACKAGES], check=True, capture_output=True)
    return py


def test_fmus_run_on_a_host_with_only_numpy_and_fmpy(clean_python):
    listed = subprocess.run([str(clean_python), "-m", "pip", "list", "--format=json"],
                            check=True, capture_output=True, text=True).stdout
    installed = {p["name"].lower() for p in json.loads(listed)}
    assert installed - {"pip", "setuptools", "wheel"} == {"numpy", "fmpy", "lxml", "attrs"}

    paths = [str(fmu_path(n)) for n in FMUS]
    proc = subprocess.run([str(clean_python), "-c", SCRIPT, *paths], capture_output=True,
                          text=True, cwd="/", timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    there = json.loads(proc.stdout)
    mods = there.pop("modules")
    assert set(mods) == {"pythonfmu"}                       # no scipy, not this project
    assert "/resources/pythonfmu/" in mods["pythonfmu"]     # pythonfmu packed in the FMU

    from fmpy import simulate_fmu
    for p in paths:
        here = [[float(x) for x in row] for row in simulate_fmu(p, stop_time=STOP, output_interval=STEP)]
        assert len(there[p]) == round(STOP / STEP) + 1
        assert there[p] == here, p                           # bit-identical across hosts
