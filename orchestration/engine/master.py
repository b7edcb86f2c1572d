"""The co-simulation master: fixed communication step, per-component step multiples, one
Gauss-Seidel sweep per step.

Sweep at t_n = t0 + n h (order `sensors, adcs_fsw, plant`):
  1. timed events due at t_n set their inputs;
  2. sensors.doStep(t_n, m_s h) with the plant's outputs at t_n (its samples in [t_n, t_n + h));
  3. adcs_fsw.doStep(t_n, m_f h) with those measurements: commands for t_n;
  4. the recorded row for t_n is taken here: plant truth, measurements and estimates all at t_n;
  5. plant.doStep(t_n, m_p h) integrating t_n -> t_n + h with the commands held.
So the measurement-to-command delay inside a step is zero, a command acts over the following
plant step (zero-order hold), and there is no algebraic loop: each component reads only values
computed earlier in the sweep. A component with multiple m steps at every m-th point by m h
(its last step clipped at the stop time) with its inputs held; its outputs stay on the bus
between its steps.

Data exchange: all values live on two buses (float64 for Reals; int32 for Integers and
Booleans, which FMI 2.0 passes as C ints). Per component and step there is one fmi2GetReal
(and one fmi2GetInteger/Boolean when it has such outputs in use) straight into its slice of the
bus, and one fmi2SetReal (Integer, Boolean) straight from the bus when the inputs sit contiguously
there (a producer's outputs are laid out in its consumer's input order), else from a
preallocated array filled by one numpy take. The value-reference and value arrays are ctypes
arrays built once, passed as they are to the FMU's C functions fmi2GetReal/fmi2SetReal (with the
argument types fmpy set; fmpy's Python wrapper is bypassed, about 0.3 of the 2.5-3 us of a
24-value fmi2GetReal), with no per-call list conversion.

Algorithm "jacobi" (libcosim's fixed-step master): at t_n every component steps with the
others' outputs at t_n (all inputs set before any doStep, all outputs read after the last);
the row for t_n is recorded before the step. The measurement then reaches the flight software
one step later and its command the plant one step after that: truth -> torque is delayed by
2 h compared with the Gauss-Seidel sweep. Every component steps every step (multiples 1).

Initialisation runs in the order plant, sensors, adcs_fsw: each FMU is initialised with the outputs
of those initialised before it (the plant's inputs keep their start values, zero commands).

Engines: "fmi" loads each FMU's binary with fmpy; "inprocess" (orchestration.engine.inprocess) calls
each model core's adcs_* functions in the FMU's binary directly, behind the same calls, so the
buses and the sweep order are shared and the results are bit-identical; only fmpy and the FMI
layer are left out. Either way the loop runs in C (orchestration/engine/loop.py: the same calls in the
same order) wherever a C compiler is found, and here otherwise. timing()["loop"] says which ran.
"""
from __future__ import annotations

import collections
import contextlib
import ctypes
import math
import time as _time
from ctypes import POINTER, c_double, c_int, c_uint

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2True,
    free,
)
from fmpy.logging import addLoggerProxy

from orchestration.engine.inprocess import InProcessSlave
from orchestration.engine.loop import CLoop
from orchestration.errors import FmuCallError, ScenarioError
from orchestration.names import Spelling

ENGINES = ("fmi", "inprocess")
ALGORITHMS = ("gauss-seidel", "jacobi")

_TYPES = ("Real", "Integer", "Boolean")
_CTYPE = {"Real": c_double, "Integer": c_int, "Boolean": c_int}
_NPTYPE = {"Real": np.float64, "Integer": np.int32, "Boolean": np.int32}
_BUS = {"Real": "real", "Integer": "int", "Boolean": "int"}
_EPS = 1e-9
_WARNING = 1  # fmi2Warning: a larger status is a failed call


def _fail(function, status: int):
    """A failed low-level call, raised as fmpy's wrapper would have raised it."""
    raise FMICallException(function.__name__, status)


class _Instance:
    """One FMU instance (through fmpy, or in-process), its log and its preallocated exchange
    arrays."""

    def __init__(self, info, multiple: int, engine: str = "fmi"):
        self.info = info
        self.name = info.name
        self.multiple = multiple
        self.messages: collections.deque[tuple[int, str]] = collections.deque(maxlen=100)
        if engine == "inprocess":
            self.fmu = InProcessSlave(info)
        else:
            self.fmu = FMU2Slave(guid=info.model_description.guid, unzipDirectory=str(info.unzip_dir),
                                 modelIdentifier=info.model_identifier, instanceName=info.name)
        self.gets: list = []     # (getter, vr array, n, value pointer into the bus), every step
        self.rec_gets: list = []  # the same for outputs only recorded, read per recorded row
        self.sets: list = []     # (setter, vr array, n, value array, bus, source indices, pointer)
        self.step_time = 0.0     # s of wall time inside doStep
        self.exchange_time = 0.0  # s of wall time in this instance's get/set calls
        self.state = "loaded"    # loaded, instantiated, failed, fatal, freed

    def instantiate(self):
        if isinstance(self.fmu, InProcessSlave):
            self.fmu.instantiate(lambda status, text: self.messages.append((status, text)))
            self.state = "instantiated"
            return

        self._callbacks = routed_callbacks(self, self.messages)   # kept alive: the C side points into it
        self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks)
        self.state = "instantiated"

    def set_values(self, items):
        """Set [(scalar name, value)] with the list API (initialisation and events only)."""
        by_type = collections.defaultdict(lambda: ([], []))
        for name, value in items:
            sv = self.info.variables[name]
            vrs, vals = by_type[sv.type]
            vrs.append(sv.valueReference)
            vals.append(value)
        setters = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                   "Enumeration": self.fmu.setInteger, "Boolean": self.fmu.setBoolean,
                   "String": self.fmu.setString}
        for t, (vrs, vals) in by_type.items():
            setters[t](vrs, vals)

    def get_value(self, name: str):
        sv = self.info.variables[name]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Enumeration": self.fmu.getInteger, "Boolean": self.fmu.getBoolean,
                  "String": self.fmu.getString}[sv.type]
        value = getter([sv.valueReference])[0]
        return bool(value) if sv.type == "Boolean" else value

    def close(self):
        if self.state == "instantiated":
            try:
                self.fmu.terminate()
            except FMICallException:
                pass
        if self.state in ("instantiated", "failed"):
            self.fmu.freeInstance()  # after fmi2Fatal no call is allowed: the instance is left
        _LOGS.pop(id(self), None)
        self.state = "freed"


# fmpy's addLoggerProxy keeps ONE logger for the whole process (the last one added), so a
# logger per instance would receive every instance's messages: route them instead by the
# componentEnvironment each instance passes back, to the log of the instance that wrote them.
_LOGS: dict[int, collections.deque] = {}


def _route_log(env, instance, status, category, message):
    log = _LOGS.get(env or 0)
    if log is not None:
        log.append((status, message.decode("utf-8", errors="replace") if message else ""))


_LOG_ROUTER = fmi2CallbackLoggerTYPE(_route_log)


def routed_callbacks(owner, messages) -> fmi2CallbackFunctions:
    """fmpy's callbacks for an instance of `owner`'s, its log messages routed to `messages` until
    _LOGS.pop(id(owner)); keep the result as long as the instance lives."""
    _LOGS[id(owner)] = messages
    cb = fmi2CallbackFunctions()
    cb.logger = _LOG_ROUTER
    cb.componentEnvironment = id(owner)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(cb))
    return cb


class Master:
    """Run one system from `start_time` to `stop_time` with step `step`.

    start_values: [(component, scalar, value)] set before initialisation (parameter set,
    overrides, initial inputs); actions: events.Action list; record: [(component, scalar)]
    outputs to record every `record_every` steps into `recorder` (a CsvRecorder or None);
    engine: "fmi" (the FMUs through fmpy) or "inprocess" (their model cores called directly);
    algorithm: "gauss-seidel" (the sweep) or "jacobi" (see the module docstring).
    """

    def __init__(self, system, *, step: float, start_time: float, stop_time: float,
                 order, multiples: dict[str, int] | None = None,
                 start_values=(), actions=(), record=(), record_every: int = 1, recorder=None,
                 engine: str = "fmi", algorithm: str = "gauss-seidel"):
        if engine not in ENGINES:
            raise ScenarioError(f"unknown engine {engine!r} (one of {', '.join(ENGINES)})")
        if algorithm not in ALGORITHMS:
            raise ScenarioError(f"unknown algorithm {algorithm!r} (one of {', '.join(ALGORITHMS)})")
        if algorithm == "jacobi" and any(int(m) != 1 for m in (multiples or {}).values()):
            raise ScenarioError("the jacobi algorithm steps every component every step: multiples must be 1")
        self.algorithm = algorithm
        if sorted(order) != sorted(system.components):
            raise ScenarioError(f"sweep order {list(order)} does not match the components "
                                f"{list(system.components)}")
        multiples = multiples or {}
        unknown = set(multiples) - set(order)
        if unknown:
            raise ScenarioError(f"step multiples for unknown components {sorted(unknown)}")
        self.system = system
        self.step = float(step)
        self.start_time = float(start_time)
        self.stop_time = float(stop_time)
        n = (self.stop_time - self.start_time) / self.step
        self.n_steps = int(round(n))
        if self.n_steps < 1 or abs(n - self.n_steps) > _EPS * max(1.0, n):
            raise ScenarioError(f"stop time {self.stop_time:g} s - start time {self.start_time:g} s "
                                f"is not a whole number of {self.step:g} s steps")
        self.order = list(order)
        self._names = Spelling("Master.value")
        self.engine = engine
        self.instances = {name: _Instance(system.components[name], int(multiples.get(name, 1)), engine)
                          for name in order}
        self.start_values = list(start_values)
        self.actions = list(actions)
        self.record = list(record)
        self.record_every = int(record_every)
        self.recorder = recorder
        self.steps_done = 0
        self.time = self.start_time
        self.applied: list[tuple[float, float, str]] = []   # (requested, applied time, label)
        self.wall_time = 0.0
        self.cpu_time = 0.0   # s of this process's CPU time in run(): robust on a loaded machine
        self._loop = None     # the C loop (a CLoop), False: the Python loop here
        self._build_buses()

    # ------------------------------------------------------------------ exchange plan
    def _build_buses(self):
        infos = self.system.components
        linked = {(c.start, c.start_var) for c in self.system.connections}
        self.pos: dict[tuple[str, str], tuple[str, int]] = {}
        # (component, type, every step?) -> output scalars; record-only outputs are read only
        # when a row is recorded, which gives the same values (outputs change only in doStep)
        plan = collections.defaultdict(list)
        # a producer's linked outputs are read in its consumers' input order, so that a
        # consumer fed by one producer finds its inputs contiguous on the bus (no copy)
        # (an output feeding several consumers follows the one it feeds most inputs)
        fan = collections.Counter((c.start, c.end) for c in self.system.connections)
        rank = {}
        for c in sorted(self.system.connections, key=lambda c: (fan[(c.start, c.end)], self.order.index(c.end))):
            rank[(c.start, c.start_var)] = (self.order.index(c.end), infos[c.end].variables[c.end_var].valueReference)
        for comp, name in sorted(linked | set(self.record),
                                 key=lambda k: (k[0], rank.get(k, (len(self.order), 0)),
                                                infos[k[0]].variables[k[1]].valueReference)):
            sv = infos[comp].variables[name]
            if sv.type not in _TYPES:
                raise ScenarioError(f"{comp}.{name}: {sv.type} signals cannot be exchanged or recorded")
            plan[(comp, sv.type, (comp, name) in linked)].append(sv)
        sizes = {"real": 0, "int": 0}
        regions = []
        for (comp, t, every), svs in plan.items():
            bus = _BUS[t]
            regions.append((comp, t, every, svs, bus, sizes[bus]))
            for k, sv in enumerate(svs):
                self.pos[(comp, sv.name)] = (bus, sizes[bus] + k)
            sizes[bus] += len(svs)
        self.buses = {"real": np.zeros(max(sizes["real"], 1), np.float64),
                      "int": np.zeros(max(sizes["int"], 1), np.int32)}
        for comp, t, every, svs, bus, offset in regions:
            inst = self.instances[comp]
            n = len(svs)
            vr = (c_uint * n)(*[sv.valueReference for sv in svs])
            ptr = (_CTYPE[t] * n).from_buffer(self.buses[bus], offset * self.buses[bus].itemsize)
            (inst.gets if every else inst.rec_gets).append((t, vr, n, ptr))
        ins = collections.defaultdict(list)  # (end component, type) -> [(end sv, source position)]
        self._init_links = collections.defaultdict(list)  # end component -> [(end, start comp, start)]
        for c in self.system.connections:
            sv = infos[c.end].variables[c.end_var]
            ins[(c.end, sv.type)].append((sv, self.pos[(c.start, c.start_var)]))
            self._init_links[c.end].append((c.end_var, c.start, c.start_var))
        for (comp, t), items in ins.items():
            items.sort(key=lambda it: it[0].valueReference)
            n = len(items)
            vr = (c_uint * n)(*[sv.valueReference for sv, _ in items])
            idx = np.array([p[1] for _, p in items], np.intp)
            bus = self.buses[_BUS[t]]
            if np.array_equal(idx, np.arange(idx[0], idx[0] + n)):  # contiguous: set from the bus
                ptr = (_CTYPE[t] * n).from_buffer(bus, int(idx[0]) * bus.itemsize)
                self.instances[comp].sets.append((t, vr, n, None, None, None, ptr))
            else:
                vals = np.zeros(n, _NPTYPE[t])
                ptr = vals.ctypes.data_as(POINTER(_CTYPE[t]))
                self.instances[comp].sets.append((t, vr, n, vals, bus, idx, ptr))
        # recording: each column's place in a row of doubles, real ones and int ones
        kinds = [self.pos[k] for k in self.record]
        self._rec_real = np.array([i for b, i in kinds if b == "real"], np.intp)
        self._rec_int = np.array([i for b, i in kinds if b == "int"], np.intp)
        self._rec_real_at = np.array([k for k, (b, _) in enumerate(kinds) if b == "real"], np.intp)
        self._rec_int_at = np.array([k for k, (b, _) in enumerate(kinds) if b == "int"], np.intp)

    def _bind_calls(self):
        """Replace type names by each instance's low-level functions (after loading): the FMU's
        C functions themselves, with the argument types fmpy gave them (fmpy's Python wrapper
        around every call is left out of the loop), or the model core's of the same signature.
        Both return the FMI status, which the loop checks (_fail)."""
        for inst in self.instances.values():
            lib = inst.fmu.dll
            get = {t: getattr(lib, f"fmi2Get{t}") for t in _TYPES}
            put = {t: getattr(lib, f"fmi2Set{t}") for t in _TYPES}
            inst.gets = [(get[t], vr, n, ptr) for t, vr, n, ptr in inst.gets]
            inst.rec_gets = [(get[t], vr, n, ptr) for t, vr, n, ptr in inst.rec_gets]
            inst.sets = [(put[t], vr, n, vals, bus, idx, ptr) for t, vr, n, vals, bus, idx, ptr in inst.sets]
            inst.do_step = lib.fmi2DoStep

    # ------------------------------------------------------------------ life cycle
    def initialize(self):
        by_comp = collections.defaultdict(list)
        for comp, name, value in self.start_values:
            by_comp[comp].append((name, value))
        done = set()
        for name in self.order[-1:] + self.order[:-1]:
            inst = self.instances[name]
            with self._guard(inst, "initialisation"):
                inst.instantiate()
                inst.fmu.setupExperiment(startTime=self.start_time, stopTime=self.stop_time)
                inst.fmu.enterInitializationMode()
                inst.set_values(by_comp[name])
                inst.set_values([(end, self.instances[src].get_value(start))
                                 for end, src, start in self._init_links[name] if src in done])
                inst.fmu.exitInitializationMode()
            done.add(name)
        self._bind_calls()
        for inst in self.instances.values():
            with self._guard(inst, "initialisation"):
                c = inst.fmu.component
                for getter, vr, n, ptr in inst.gets:
                    if (status := getter(c, vr, n, ptr)) > _WARNING:
                        _fail(getter, status)

    def run(self, progress=None, progress_every: int = 100, steps: int | None = None):
        """Step to the stop time, or by at most `steps` steps (call again to go on).
        `progress(t)` is called every `progress_every` steps."""
        h, t0 = self.step, self.start_time
        sweep = [self.instances[n] for n in self.order]
        head, last = sweep[:-1], sweep[-1]
        actions = collections.deque(self.actions)
        while actions and actions[0].step < self.steps_done:
            actions.popleft()
        record_every = self.record_every if self.recorder is not None else 0
        n_steps = self.n_steps
        end = n_steps if steps is None else min(n_steps, self.steps_done + int(steps))
        jacobi = self.algorithm == "jacobi"
        if self._loop is None:
            self._loop = CLoop.for_master(self) or False
        wall0, cpu0 = _time.perf_counter(), _time.process_time()
        try:
            if self._loop:
                self._run_c(actions, end, progress, progress_every)
            else:
                for n in range(self.steps_done, end):
                    t = t0 + n * h
                    self.time = t
                    while actions and actions[0].step == n:
                        self._apply(actions.popleft(), t)
                    if jacobi:
                        if record_every and n % record_every == 0:
                            self._record(t)
                        self._step_jacobi(sweep, t, h)
                        self.steps_done = n + 1
                        if progress is not None and self.steps_done % progress_every == 0:
                            progress(t0 + self.steps_done * h)
                        continue
                    for inst in head:
                        if n % inst.multiple == 0:
                            self._step(inst, t, min(inst.multiple, n_steps - n) * h)
                    if record_every and n % record_every == 0:
                        self._record(t)
                    if n % last.multiple == 0:
                        self._step(last, t, min(last.multiple, n_steps - n) * h)
                    self.steps_done = n + 1
                    if progress is not None and self.steps_done % progress_every == 0:
                        progress(t0 + self.steps_done * h)
            self.time = t0 + end * h
        finally:
            self.wall_time += _time.perf_counter() - wall0
            self.cpu_time += _time.process_time() - cpu0
        if progress is not None:
            progress(self.time)

    def _run_c(self, actions, end, progress, progress_every):
        """The loop of run() in C (orchestration/engine/loop.py): stretches of steps between the
        events and the progress points, each event applied before its step as in run()."""
        h, t0 = self.step, self.start_time
        n = self.steps_done
        while n < end:
            self.time = t0 + n * h
            while actions and actions[0].step == n:
                self._apply(actions.popleft(), self.time)
            stop = min(end, actions[0].step if actions else end)
            if progress is not None:
                stop = min(stop, (n // progress_every + 1) * progress_every)
            self._loop.run(n, stop)
            self.time = t0 + (stop - 1) * h    # the last step's time, as run() leaves it
            n = stop
            if progress is not None and n % progress_every == 0:
                progress(t0 + n * h)

    def _read_outputs(self, inst):
        """Every output of inst on the bus into the bus, as after its doStep (and a row)."""
        c = inst.fmu.component
        for getter, vr, n, ptr in inst.gets + inst.rec_gets:
            if (status := getter(c, vr, n, ptr)) > _WARNING:
                _fail(getter, status)

    def _step(self, inst, t, H):
        c = inst.fmu.component
        clock = _time.perf_counter
        try:
            w0 = clock()
            for setter, vr, n, vals, bus, idx, ptr in inst.sets:
                if bus is not None:
                    bus.take(idx, out=vals)
                if (status := setter(c, vr, n, ptr)) > _WARNING:
                    _fail(setter, status)
            w1 = clock()
            if (status := inst.do_step(c, t, H, fmi2True)) > _WARNING:
                _fail(inst.do_step, status)
            w2 = clock()
            for getter, vr, n, ptr in inst.gets:
                if (status := getter(c, vr, n, ptr)) > _WARNING:
                    _fail(getter, status)
            inst.step_time += w2 - w1
            inst.exchange_time += w1 - w0 + clock() - w2
        except FMICallException as err:
            inst.state = "fatal" if err.status >= 4 else "failed"
            raise FmuCallError(inst.name, t, err.function, err.status, list(inst.messages)) from None

    def _step_jacobi(self, sweep, t, H):
        """Every component from t with the others' outputs at t (the bus as it is now)."""
        clock = _time.perf_counter
        inst = sweep[0]
        try:
            for inst in sweep:
                w0, c = clock(), inst.fmu.component
                for setter, vr, n, vals, bus, idx, ptr in inst.sets:
                    if bus is not None:
                        bus.take(idx, out=vals)
                    if (status := setter(c, vr, n, ptr)) > _WARNING:
                        _fail(setter, status)
                inst.exchange_time += clock() - w0
            for inst in sweep:
                w0 = clock()
                if (status := inst.do_step(inst.fmu.component, t, H, fmi2True)) > _WARNING:
                    _fail(inst.do_step, status)
                inst.step_time += clock() - w0
            for inst in sweep:
                w0, c = clock(), inst.fmu.component
                for getter, vr, n, ptr in inst.gets:
                    if (status := getter(c, vr, n, ptr)) > _WARNING:
                        _fail(getter, status)
                inst.exchange_time += clock() - w0
        except FMICallException as err:
            inst.state = "fatal" if err.status >= 4 else "failed"
            raise FmuCallError(inst.name, t, err.function, err.status, list(inst.messages)) from None

    def _apply(self, action, t):
        by_comp = collections.defaultdict(list)
        for comp, name, value in action.sets:
            by_comp[comp].append((name, value))
        for comp, items in by_comp.items():
            with self._guard(self.instances[comp], "event", t):
                self.instances[comp].set_values(items)
        self.applied.append((action.time, t, action.label))

    def _record(self, t):
        for inst in self.instances.values():
            if inst.rec_gets:
                c = inst.fmu.component
                try:
                    w0 = _time.perf_counter()
                    for getter, vr, n, ptr in inst.rec_gets:
                        if (status := getter(c, vr, n, ptr)) > _WARNING:
                            _fail(getter, status)
                    inst.exchange_time += _time.perf_counter() - w0
                except FMICallException as err:
                    inst.state = "fatal" if err.status >= 4 else "failed"
                    raise FmuCallError(inst.name, t, err.function, err.status,
                                       list(inst.messages)) from None
        row = np.empty((1, len(self.record)))
        row[0, self._rec_real_at] = self.buses["real"][self._rec_real]
        row[0, self._rec_int_at] = self.buses["int"][self._rec_int]
        self.recorder.write((t,), row)

    @contextlib.contextmanager
    def _guard(self, inst, where, t=None):
        """FMI failures outside the hot loop -> FmuCallError naming component, time and log."""
        try:
            yield
        except FMICallException as err:
            inst.state = "fatal" if err.status >= 4 else "failed"
            raise FmuCallError(inst.name, self.time if t is None else t,
                               f"{err.function} ({where})", err.status, list(inst.messages)) from None
        except Exception as err:  # fmpy raises a bare Exception when instantiation fails
            if inst.state != "loaded":
                raise
            raise FmuCallError(inst.name, self.time if t is None else t, f"fmi2Instantiate ({where})",
                               3, [*inst.messages, (3, str(err))]) from None

    def value(self, comp: str, name: str):
        """A variable's current value (e.g. a parameter, for the KPI context). `comp` may be an
        old spelling of the component's name (orchestration.names), as a user's stop_when
        callback may still type it."""
        if comp not in self.instances:
            comp = self._names.component(comp)
        return self.instances[comp].get_value(name)

    def timing(self) -> dict:
        """Wall time per communication step: inside each FMU's doStep, in the get/set calls
        (FMI call plus the FMU's own conversion), and the master's own work (loop, numpy
        takes, events, recording, progress): master_overhead_us = the rest. `loop` says which
        loop ran: "c" (orchestration/engine/loop.c) or "python" (this module's)."""
        steps = max(self.steps_done, 1)
        fmu = {n: i.step_time for n, i in self.instances.items()}
        exchange = sum(i.exchange_time for i in self.instances.values())
        return {
            "steps": self.steps_done,
            "loop": "c" if self._loop else "python",
            "wall_s": self.wall_time,
            "cpu_s": self.cpu_time,
            "per_step_us": 1e6 * self.wall_time / steps,
            "do_step_us": {n: 1e6 * s / steps for n, s in fmu.items()},
            "exchange_us": 1e6 * exchange / steps,
            "master_overhead_us": 1e6 * (self.wall_time - sum(fmu.values()) - exchange) / steps,
            "real_time_factor": (self.steps_done * self.step / self.wall_time
                                 if self.wall_time > 0 else math.inf),
        }

    def close(self):
        for inst in self.instances.values():
            inst.close()
