"""The master's C loop (orchestration/engine/loop.c) against its Python loop (master.py), on two test-model
FMUs (tests/support/fmi_model) coupled both ways, a.x -> b.u and b.x -> a.u: both loops, both engines,
Gauss-Seidel with step multiples and Jacobi give the same CSV bytes; the Gauss-Seidel result is
checked against the recurrence it must compute; a failure mid-run names the component, the time
and the cause and keeps the rows recorded before it."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description

from orchestration.engine import loop as c_loop
from orchestration.errors import FmuCallError
from orchestration.engine.events import Action
from orchestration.engine.master import Master
from orchestration.engine.recorder import CsvRecorder, read_signals
from orchestration.ssp.system import ComponentInfo, Connection, System
from support import fmi_builds

H, N = 0.1, 40


def _system(tmp_path) -> System:
    fmu = fmi_builds.counter()["fmi2"]
    md = read_model_description(str(fmu))
    components = {}
    for name in ("a", "b"):
        unzip = extract(str(fmu), str(tmp_path / name))
        components[name] = ComponentInfo(name, "Counter.fmu", fmu, unzip, md,
                                         {v.name: v for v in md.modelVariables})
    links = [Connection(src, f"x[{i}]", dst, f"u[{i}]") for src, dst in (("a", "b"), ("b", "a")) for i in (1, 2, 3)]
    return System(fmu, components, links, {})


RECORD = [("a", "x[1]"), ("b", "x[1]"), ("a", "x[3]"), ("b", "count"), ("a", "over")]


def _run(tmp_path, name, *, engine="fmi", c=True, multiples=None, algorithm="gauss-seidel", actions=(),
         monkeypatch=None):
    if not c:
        monkeypatch.setattr(c_loop, "_LIB", None)
    out = tmp_path / f"{name}.csv"
    system = _system(tmp_path / name)
    rec = CsvRecorder(out, [f"{k}.{v}" for k, v in RECORD])
    start = [("a", "u[1]", 1.0), ("a", "offset[1]", 0.5), ("b", "offset[3]", -1.0), ("b", "limit", 1),
             ("a", "limit", 3)]
    m = Master(system, step=H, start_time=0.0, stop_time=N * H, multiples=multiples, order=["a", "b"],
               start_values=start,
               actions=list(actions), record=RECORD, record_every=2, recorder=rec, engine=engine,
               algorithm=algorithm)
    try:
        m.initialize()
        m.run(progress=lambda t: None, progress_every=7)
    finally:
        rec.close()
        m.close()
        if not c:
            monkeypatch.undo()
    return out, m


@pytest.mark.parametrize("multiples,algorithm", [(None, "gauss-seidel"), ({"a": 3, "b": 2}, "gauss-seidel"),
                                                 (None, "jacobi")])
def test_the_c_loop_is_the_python_loop_bit_for_bit(tmp_path, monkeypatch, multiples, algorithm):
    runs = {}
    for engine in ("fmi", "inprocess"):
        for c in (True, False):
            path, m = _run(tmp_path, f"{engine}{c}", engine=engine, c=c, multiples=multiples,
                           algorithm=algorithm, monkeypatch=monkeypatch)
            assert m.timing()["loop"] == ("c" if c else "python")
            runs[(engine, c)] = path.read_bytes()
    assert len(set(runs.values())) == 1
    assert runs[("fmi", True)].count(b"\n") == N // 2 + 1


def test_gauss_seidel_computes_its_recurrence(tmp_path):
    """a steps first with b's outputs of the last step, then b with a's new ones:
    a_{n+1} = a_n + 2 h (b_n + o_a), b_{n+1} = b_n + 2 h (a_{n+1} + o_b) per axis; the row of
    t_n is taken before the last component steps: (a_{n+1}, b_n)."""
    path, m = _run(tmp_path, "gs")
    s = read_signals(path, {"b.count": "Integer", "a.over": "Boolean"})
    a, b = np.zeros(3), np.zeros(3)
    off_a, off_b = np.array([0.5, 0, 0]), np.array([0, 0, -1.0])
    expected = []
    for n in range(N):
        a = a + H * 2.0 * (b + off_a)
        if n % 2 == 0:
            expected.append((a[0], b[0], a[2]))
        b = b + H * 2.0 * (a + off_b)
    got = np.column_stack([s["a.x[1]"], s["b.x[1]"], s["a.x[3]"]])
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-15)
    assert list(s["b.count"]) == list(range(0, N, 2))
    t = m.timing()
    assert t["loop"] == "c" and t["do_step_us"]["a"] > 0 and t["exchange_us"] > 0


@pytest.mark.parametrize("engine", ["fmi", "inprocess"])
def test_a_failure_names_component_time_and_cause_and_keeps_the_rows(tmp_path, engine):
    bad = Action(step=11, time=11 * H, label="bump", sets=(("b", "bump", -1),))
    with pytest.raises(FmuCallError) as err:
        _run(tmp_path, f"fail{engine}", engine=engine, actions=[bad])
    e = err.value
    assert (e.component, e.function, e.status) == ("b", "fmi2DoStep", 3) and e.time == pytest.approx(1.1)
    assert "b: input bump = -1 is invalid: must be >= 0" in str(e)
    rows = (tmp_path / f"fail{engine}.csv").read_text().splitlines()
    assert len(rows) == 1 + 6    # the header and the rows of steps 0, 2, .., 10
