"""A clean host: the native FMUs need nothing on it, the Python flavour only CPython.

A fresh virtual environment (no system site-packages) gets fmpy and what fmpy itself needs
(numpy, lxml, attrs), nothing else: no pythonfmu, no scipy, not this project. There
fmpy.simulate_fmu runs each FMU for a few steps; a native FMU imports no Python at all, a
Python-flavour FMU brings pythonfmu in its own resources; the results must be bit-identical
to the same runs here.
Wheels come from build/wheelhouse, filled once from the package index.
"""
import importlib.metadata as md
import json
import subprocess
import sys
import venv

import pytest

from support.fmu_harness import ROOT, fmu_path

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
out["modules"] = {m: getattr(sys.modules[m], "__file__", None) for m in ("pythonfmu", "scipy", "fmus", "numpy") if m in sys.modules}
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


def _run_there(clean_python, paths):
    proc = subprocess.run([str(clean_python), "-c", SCRIPT, *map(str, paths)], capture_output=True,
                          text=True, cwd="/", timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    there = json.loads(proc.stdout)
    return there.pop("modules"), there


def _same_as_here(there, paths):
    from fmpy import simulate_fmu
    for p in map(str, paths):
        here = [[float(x) for x in row] for row in simulate_fmu(p, stop_time=STOP, output_interval=STEP)]
        assert len(there[p]) == round(STOP / STEP) + 1
        assert there[p] == here, p                           # bit-identical across hosts


def test_the_host_has_only_fmpy_and_what_fmpy_needs(clean_python):
    listed = subprocess.run([str(clean_python), "-m", "pip", "list", "--format=json"],
                            check=True, capture_output=True, text=True).stdout
    installed = {p["name"].lower() for p in json.loads(listed)}
    assert installed - {"pip", "setuptools", "wheel"} == {"numpy", "fmpy", "lxml", "attrs"}


def test_the_native_fmus_need_nothing_on_the_host(clean_python):
    paths = [fmu_path(n) for n in FMUS]
    mods, there = _run_there(clean_python, paths)
    assert "pythonfmu" not in mods and "scipy" not in mods and "fmus" not in mods
    _same_as_here(there, paths)


def test_the_python_flavour_brings_pythonfmu_along(clean_python):
    paths = [ROOT / "build" / "fmus" / "python" / f"{n}.fmu" for n in FMUS]
    mods, there = _run_there(clean_python, paths)
    assert "/resources/pythonfmu/" in mods["pythonfmu"] and "scipy" not in mods and "fmus" not in mods
    _same_as_here(there, paths)
