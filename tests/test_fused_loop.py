"""The in-process engine's C loop (orchestration/fused_loop.c, fused.py): the loop itself on
components made here (order, links, rows, the codes that stop it and the resumption), and
the system through it against the master's own loop and the FMUs, to the bit: scenarios with
events and mode changes, a component stepped by its adapter (no compiled step), failures
of each kind, and an early stop."""
from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, c_double, c_int64

import pytest

from orchestration import fused, ssp_gen
from orchestration.api import run_scenario
from orchestration.errors import FmuCallError
from orchestration.master import Master
from orchestration.recorder import CsvRecorder
from orchestration.scenario import SWEEP_ORDER, Event, load_scenario
from orchestration.ssp_package import FMU_DIR, build_ssp
from orchestration.system import load_system

needs_fmus = pytest.mark.skipif(
    not all((FMU_DIR / f"{c.model_identifier}.fmu").exists() for c in ssp_gen.COMPONENTS),
    reason="build/fmus lacks an FMU: run `make build`")

STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, c_double, c_double, POINTER(c_double), POINTER(c_double))


# ---------------------------------------------------------------------------- the C loop alone
class _Toy:
    """Two components in sweep order: A (out = t, in + 1) and B (out = 2 in), A's input linked
    to B's output and B's to A's second; a row (A.out[0], B.out[0]) every 2 steps."""

    def __init__(self, codes=None, bad_in_at=None, bad_out_at=None, max_rows=8):
        self.lib = fused._library()
        self.calls = []
        self.codes = dict(codes or {})        # (component, step n) -> code returned once
        self.bad_out_at = bad_out_at
        self.a_in, self.a_out = (c_double * 1)(0.0), (c_double * 2)()
        self.b_in, self.b_out = (c_double * 1)(), (c_double * 1)()
        self.bad_in_at = bad_in_at
        h = 0.5

        def step_a(ctx, t, hh, inp, out):
            n = round(t / h)
            self.calls.append(("A", n))
            if self.codes.pop(("A", n), 0):
                return 7
            out[0], out[1] = t, inp[0] + 1.0
            return 0

        def step_b(ctx, t, hh, inp, out):
            n = round(t / h)
            self.calls.append(("B", n))
            if self.codes.pop(("B", n), 0):
                return 9
            out[0] = math.nan if n == self.bad_out_at else 2.0 * inp[0]
            return 0
        self._fns = (STEP(step_a), STEP(step_b))
        L = self.L = fused._Loop()
        L.n_comp, L.t0, L.h = 2, 0.0, h
        self._dst = (c_int64 * 1)(0)
        self._src_a = (POINTER(c_double) * 1)(ctypes.cast(self.b_out, POINTER(c_double)))
        self._src_b = (POINTER(c_double) * 1)(ctypes.cast(ctypes.byref(self.a_out, 8), POINTER(c_double)))
        for c, fn, inp, out, src in ((L.comp[0], self._fns[0], self.a_in, self.a_out, self._src_a),
                                     (L.comp[1], self._fns[1], self.b_in, self.b_out, self._src_b)):
            c.step = ctypes.cast(fn, ctypes.c_void_p).value
            c.inp, c.out = ctypes.cast(inp, POINTER(c_double)), ctypes.cast(out, POINTER(c_double))
            c.n_in, c.n_out, c.n_links = 1, len(out), 1
            c.link_dst, c.link_src = self._dst, src
        self._rec = (POINTER(c_double) * 2)(ctypes.cast(self.a_out, POINTER(c_double)),
                                            ctypes.cast(self.b_out, POINTER(c_double)))
        self._rows, self._row_step = (c_double * (2 * max_rows))(), (c_int64 * max_rows)()
        L.every, L.n_rec, L.rec_src, L.rows, L.row_step, L.max_rows = 2, 2, self._rec, self._rows, self._row_step, max_rows

    def run(self, n_end):
        if self.bad_in_at is not None and self.L.n == self.bad_in_at:
            self.b_out[0] = math.inf      # A's input, copied from B before A steps
        return self.lib.fused_run(ctypes.addressof(self.L), n_end)

    def rows(self):
        return [(self._row_step[r], self._rows[2 * r], self._rows[2 * r + 1]) for r in range(self.L.n_rows)]


def _reference(n_steps, h=0.5):
    """The Gauss-Seidel sweep of _Toy in Python: rows (n, A.out[0], B.out[0]) before B steps."""
    a_out, b_out, rows = [0.0, 0.0], 0.0, []
    for n in range(n_steps):
        a_out = [n * h, b_out + 1.0]
        if n % 2 == 0:
            rows.append((n, a_out[0], b_out))
        b_out = 2.0 * a_out[1]
    return rows, a_out, b_out


def test_the_loop_sweeps_links_and_records_as_the_master():
    toy = _Toy()
    assert toy.run(7) == fused._RUN_DONE
    rows, a_out, b_out = _reference(7)
    assert toy.rows() == rows and list(toy.a_out) == a_out and toy.b_out[0] == b_out
    assert toy.calls == [(c, n) for n in range(7) for c in "AB"] and (toy.L.n, toy.L.pos) == (7, 0)


def test_a_component_code_stops_the_loop_and_the_step_resumes():
    toy = _Toy(codes={("B", 3): 1, ("A", 5): 1})
    assert toy.run(7) == fused._RUN_COMPONENT and (toy.L.n, toy.L.pos, toy.L.rc) == (3, 2, 9)
    assert toy.run(7) == fused._RUN_COMPONENT and (toy.L.n, toy.L.pos, toy.L.rc) == (5, 0, 7)
    assert toy.run(7) == fused._RUN_DONE
    rows, a_out, b_out = _reference(7)
    assert toy.rows() == rows and toy.b_out[0] == b_out       # the row of step 4 once, not twice
    assert toy.calls.count(("B", 3)) == 2 and toy.calls.count(("A", 5)) == 2


def test_non_finite_values_stop_the_loop_at_their_component():
    toy = _Toy(bad_in_at=4)
    toy.run(4)
    assert toy.run(9) == fused._RUN_BAD_INPUT and (toy.L.n, toy.L.pos) == (4, 0)
    assert ("A", 4) not in toy.calls                       # refused before its step
    toy = _Toy(bad_out_at=2)
    assert toy.run(9) == fused._RUN_BAD_OUTPUT and (toy.L.n, toy.L.pos) == (2, 2)


def test_a_full_row_buffer_stops_the_loop_until_it_is_emptied():
    toy = _Toy(max_rows=2)
    assert toy.run(9) == fused._RUN_ROWS_FULL and toy.L.n == 4 and len(toy.rows()) == 2
    first = toy.rows()
    toy.L.n_rows = 0
    assert toy.run(9) == fused._RUN_ROWS_FULL
    toy.L.n_rows = 0
    assert toy.run(9) == fused._RUN_DONE
    assert first + toy.rows() == _reference(9)[0][:2] + _reference(9)[0][4:]


# ---------------------------------------------------------------------------- the system
@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


def _master_run(ssp, scenario, out, stop, loop, adapter_steps=()):
    """The scenario through a Master of engine "inprocess" with its C loop (loop "fused"; the
    components in adapter_steps stepped by their adapters) or its own loop ("master")."""
    from orchestration.api import _plan, start_values
    sc = load_scenario(scenario)
    with load_system(ssp) as system:
        values, named = start_values(system, sc, {}, [])
        record, every, actions = _plan(system, sc, values, named)
        m = Master(system, step=sc.step, start_time=sc.start_time, stop_time=stop, order=SWEEP_ORDER,
                   start_values=values, actions=actions, record=record, record_every=every, engine="inprocess")
        out.mkdir(parents=True)
        m.recorder = CsvRecorder(out / "signals.csv", [f"{c}.{n}" for c, n in record])
        m.initialize()
        if loop == "master":
            m._fused = False
        for name in adapter_steps:
            m.instances[name].fmu.slave.model.fused = lambda h: None
        m.run(progress=lambda t: None)
        assert m.timing()["loop"] == loop
        if loop == "fused":
            assert [c.python for c in m._fused.comps] == \
                [n in adapter_steps or not hasattr(m.instances[n].fmu.slave.model, "fused") for n in m.order]
        m.recorder.close()
        m.close()
    return (out / "signals.csv").read_bytes()


@needs_fmus
@pytest.mark.parametrize("scenario, stop", [("conasat-wheel-failure", 400.0), ("conasat-acquisition", 300.0),
                                            ("goliat-case2", 100.0)])
def test_the_c_loop_gives_the_bits_of_the_masters_loop(ssp, tmp_path, scenario, stop):
    own = _master_run(ssp, scenario, tmp_path / "master", stop, "master")
    assert own.count(b"\n") > 50
    assert _master_run(ssp, scenario, tmp_path / "fused", stop, "fused") == own
    assert _master_run(ssp, scenario, tmp_path / "adapter", stop, "fused", adapter_steps=("fsw", "plant")) == own


@needs_fmus
@pytest.mark.parametrize("event, component, cause", [
    ({"sensors.gyro_fault": 9}, "sensors", "gyro_fault"),
    ({"fsw.mode_request": 7}, "fsw", "mode_request"),
    ({"plant.wheel_failed[1]": True, "sensors.css_fault": 5}, "sensors", "css_fault"),
])
def test_failures_read_as_through_the_fmus(ssp, tmp_path, event, component, cause):
    sc = load_scenario("conasat-nominal")
    sc.record_signals, sc.kpis = ["fsw.mode", "plant.w_BI_B"], {}
    sc.events = [Event(3.05, event)]
    errors = {}
    for e in ("fmi", "inprocess"):
        with pytest.raises(FmuCallError) as info:
            run_scenario(sc, stop_time=10.0, ssp=ssp, plots=False, out_dir=tmp_path / e, engine=e)
        errors[e] = info.value
    a, b = errors["fmi"], errors["inprocess"]
    assert (a.component, a.time, a.function, a.status, str(a)) == (b.component, b.time, b.function, b.status, str(b))
    assert b.component == component and cause in str(b) and b.time == pytest.approx(3.1)
    assert a.messages[0] == b.messages[0]
    assert (tmp_path / "fmi" / "signals.csv").read_bytes() == (tmp_path / "inprocess" / "signals.csv").read_bytes()


@needs_fmus
def test_a_diverging_plant_reads_as_through_the_fmus(ssp, tmp_path):
    errors = {}
    for e in ("fmi", "inprocess"):
        with pytest.raises(FmuCallError) as info:
            run_scenario("goliat-case1", stop_time=5.0, ssp=ssp, plots=False, out_dir=tmp_path / e, engine=e,
                         overrides={"plant.w0_BI_B_rpm": [3e6, 1e6, 2e6], "plant.integrator_step": 0.1})
        errors[e] = info.value
    a, b = errors["fmi"], errors["inprocess"]
    assert str(a) == str(b) and b.component == "plant" and "diverged" in str(b)


@needs_fmus
def test_an_early_stop_comes_at_the_same_step(ssp, tmp_path):
    def when(master):
        return master.value("fsw", "mode") == 2 and master.time >= 42.0
    runs = {e: run_scenario("conasat-nominal", stop_time=100.0, ssp=ssp, plots=False, out_dir=tmp_path / e,
                            engine=e, stop_when=when) for e in ("fmi", "inprocess")}
    assert runs["fmi"].summary["stopped_early_at"] == runs["inprocess"].summary["stopped_early_at"] == 50.0
    assert runs["inprocess"].summary["timing"]["loop"] == "fused"
    assert (tmp_path / "fmi" / "signals.csv").read_bytes() == (tmp_path / "inprocess" / "signals.csv").read_bytes()


@needs_fmus
def test_a_non_finite_output_is_the_adapters_error(ssp, tmp_path):
    """A plant step that leaves a NaN in an output (its compiled step wrapped here) fails as the
    adapter's output check fails it: the component, the time and the output named."""
    from orchestration.api import _plan, start_values
    sc = load_scenario("conasat-nominal")
    with load_system(ssp) as system:
        values, named = start_values(system, sc, {}, [])
        record, every, actions = _plan(system, sc, values, named)
        m = Master(system, step=0.1, start_time=0.0, stop_time=5.0, order=SWEEP_ORDER, start_values=values,
                   actions=actions, record=record, record_every=every, engine="inprocess")
        m.recorder = CsvRecorder(tmp_path / "signals.csv", [f"{c}.{n}" for c, n in record])
        m.initialize()
        model = m.instances["plant"].fmu.slave.model
        real_fn, ctx = model.fused(0.1)
        real = STEP(real_fn)

        def poisoned(c, t, h, inp, out):
            rc = real(c, t, h, inp, out)
            if t > 1.95:
                out[5] = math.nan           # w_BI_B[2] (q_BI has 4 scalars)
            return rc
        wrapper = STEP(poisoned)
        model.fused = lambda h: (ctypes.cast(wrapper, ctypes.c_void_p).value, ctx)
        with pytest.raises(FmuCallError) as info:
            m.run()
        m.recorder.close()
        m.close()
    err = info.value
    assert err.component == "plant" and err.time == pytest.approx(2.0) and err.status == 3
    assert "output w_BI_B = " in str(err) and "nan" in str(err) and "not finite" in str(err)
    assert (tmp_path / "signals.csv").read_text().count("\n") == 1 + 3     # the rows of 0, 1 and 2 s kept
