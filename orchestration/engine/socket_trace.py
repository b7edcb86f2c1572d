"""Socket traces: everything one component saw and did in a run, to drive a replacement alone.

`adcs-cosim run SCENARIO --record-socket sensors` (run_scenario(record_sockets=[...])) writes
`trace_sensors.parquet` into the run's folder: one row per fmi2DoStep of that component with
  time        the communication point t of the step (s)
  step_size   its step size h (s); 0 on the first row, the initialisation: inputs as set in
              initialisation mode, outputs after fmi2ExitInitializationMode
  <input>     every input scalar as the FMU held it when the step began (read back with
              fmi2Get*, so connections, initial values and events are all in it)
  <output>    every output scalar after the step
Each column carries its causality, FMI type and unit as field metadata; the file's metadata
(key "adcs_cosim") holds the scenario, the master's step, start and stop time, the FMU, the
SSP and every parameter value of the component as the FMU reported it after initialisation.

Recording reads the component through its FMI functions only, so the engine must be "fmi".
"""
from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orchestration.engine.values import variable_unit
from orchestration.errors import ScenarioError

FORMAT = "adcs-cosim socket trace 1"
META_KEY = b"adcs_cosim"
_ARROW = {"Real": "float64", "Integer": "int32", "Boolean": "bool_"}
_INDEX = re.compile(r"^(?P<base>[^\[]+)\[(?P<idx>[0-9,]+)\]$")


def file_name(component: str) -> str:
    return f"trace_{component}.parquet"


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_request(system, components, engine: str) -> None:
    """Refuse a recording that cannot be made, before any output is written."""
    for comp in components:
        if comp not in system.components:
            raise ScenarioError(f"--record-socket {comp}: no such component "
                                f"(components: {', '.join(system.components)})")
    if components and engine != "fmi":
        raise ScenarioError("--record-socket reads the component through FMI: use --engine fmi")


# ---------------------------------------------------------------------------- recording
class SocketRecorder:
    """Streams one component's rows to Parquet (`path`.part, renamed when closed)."""

    def __init__(self, path: Path, master, component: str, meta: dict, batch_rows: int = 5000):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.master, self.component, self.meta = master, component, dict(meta)
        self.batch_rows = batch_rows
        self._writer = None
        self._rows: list[list] = []

    def attach(self) -> None:
        """After master.initialize(): the initialisation row, then a row per step."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        inst = self.master.instances[self.component]
        variables = list(inst.info.variables.values())
        self._fmu = inst.fmu
        self._in = _by_type([v for v in variables if v.causality == "input"])
        self._out = _by_type([v for v in variables if v.causality == "output"])
        read = [sv for group in (self._in, self._out) for _t, svs, _vrs in group for sv in svs]
        # in the file, the modelDescription's order (the inputs, then the outputs)
        columns = [v for c in ("input", "output") for v in variables if v.causality == c]
        self._order = [read.index(sv) for sv in columns]
        fields = [pa.field("time", pa.float64(), metadata={"unit": "s"}),
                  pa.field("step_size", pa.float64(), metadata={"unit": "s"})]
        fields += [pa.field(sv.name, getattr(pa, _ARROW[sv.type])(),
                            metadata={"causality": sv.causality, "type": sv.type, "unit": variable_unit(sv)})
                   for sv in columns]
        params = [{"name": sv.name, "type": sv.type, "unit": variable_unit(sv), "value": value}
                  for sv, value in zip(*self._read_parameters(variables))]
        meta = {"format": FORMAT, "component": self.component, **self.meta, "parameters": params}
        self.schema = pa.schema(fields, metadata={META_KEY: json.dumps(meta).encode()})
        self._writer = pq.ParquetWriter(self.part, self.schema)
        self._row(self.master.start_time, 0.0, self._read(self._in), self._read(self._out))
        step = inst.do_step   # the function the master's loop calls for this component's steps

        def recorded_step(c, t, h, flag):
            inputs = self._read(self._in)
            status = step(c, t, h, flag)
            if status <= 1:   # fmi2OK or fmi2Warning: the outputs are the step's
                self._row(t, h, inputs, self._read(self._out))
            return status
        inst.do_step = recorded_step

    def _read_parameters(self, variables):
        svs = [v for v in variables if v.causality == "parameter" and v.type in (*_ARROW, "String")]
        getters = {"Real": self._fmu.getReal, "Integer": self._fmu.getInteger,
                   "Boolean": self._fmu.getBoolean, "String": self._fmu.getString}
        values = []
        for sv in svs:
            x = getters[sv.type]([sv.valueReference])[0]
            values.append(x.decode() if isinstance(x, bytes) else bool(x) if sv.type == "Boolean" else x)
        return svs, values

    def _read(self, groups) -> list:
        getters = {"Real": self._fmu.getReal, "Integer": self._fmu.getInteger,
                   "Boolean": self._fmu.getBoolean}
        values = []
        for t, _svs, vrs in groups:
            got = getters[t](vrs)
            values += map(bool, got) if t == "Boolean" else got   # fmi2Boolean is a C int
        return values

    def _row(self, t, h, inputs, outputs):
        values = inputs + outputs
        self._rows.append([t, h, *(values[k] for k in self._order)])
        if len(self._rows) >= self.batch_rows:
            self._flush()

    def _flush(self):
        import pyarrow as pa
        if not self._rows:
            return
        cols = list(zip(*self._rows))
        self._writer.write_batch(pa.record_batch(
            [pa.array(c, type=f.type) for c, f in zip(cols, self.schema)], schema=self.schema))
        self._rows = []

    def close(self) -> Path | None:
        """Write what was recorded (a failed run keeps its rows) and rename the file."""
        if self._writer is None:
            return None
        self._flush()
        self._writer.close()
        self._writer = None
        self.part.replace(self.path)
        return self.path


def _by_type(svs) -> list[tuple[str, list, list]]:
    """[(FMI type, variables, value references)], one per type: one fmi2Get call each."""
    out = []
    for t in _ARROW:
        group = [sv for sv in svs if sv.type == t]
        if group:
            out.append((t, group, [sv.valueReference for sv in group]))
    others = [sv.name for sv in svs if sv.type not in _ARROW]
    if others:
        raise ScenarioError(f"--record-socket: {', '.join(others)}: only Real, Integer and Boolean "
                            "inputs and outputs can be recorded")
    return out


# ---------------------------------------------------------------------------- reading
def read_meta(path) -> dict:
    """The file's metadata alone (the rows are not read)."""
    import pyarrow.parquet as pq
    return json.loads(pq.read_schema(path).metadata[META_KEY])


@dataclass
class Trace:
    """A socket trace read back: columns as numpy arrays, row 0 the initialisation."""
    path: Path
    meta: dict
    time: np.ndarray
    step_size: np.ndarray
    inputs: dict[str, np.ndarray]     # scalar name -> column, in the file's order
    outputs: dict[str, np.ndarray]
    units: dict[str, str]              # scalar name -> unit, inputs and outputs
    types: dict[str, str]              # scalar name -> FMI type

    @classmethod
    def read(cls, path) -> "Trace":
        import pyarrow.parquet as pq
        path = Path(path)
        if not path.is_file():
            raise ScenarioError(f"trace {path} does not exist")
        try:
            table = pq.read_table(path)
            meta = json.loads(table.schema.metadata[META_KEY])
        except Exception as err:  # noqa: BLE001 - not Parquet, or not one of our traces
            raise ScenarioError(f"{path}: not a socket trace ({err})") from None
        if meta.get("format") != FORMAT:
            raise ScenarioError(f"{path}: format {meta.get('format')!r}, expected {FORMAT!r}")
        inputs, outputs, units, types = {}, {}, {}, {}
        for f in table.schema:
            md = {k.decode(): v.decode() for k, v in (f.metadata or {}).items()}
            if "causality" not in md:
                continue
            column = table.column(f.name).to_numpy()
            (inputs if md["causality"] == "input" else outputs)[f.name] = column
            units[f.name], types[f.name] = md["unit"], md["type"]
        return cls(path, meta, table.column("time").to_numpy(), table.column("step_size").to_numpy(),
                   inputs, outputs, units, types)

    @property
    def component(self) -> str:
        return self.meta["component"]

    @property
    def scenario(self) -> str:
        return self.meta["scenario"]

    @property
    def parameters(self) -> dict:
        """Scalar name -> value of every parameter, as the recorded FMU reported it."""
        return {p["name"]: p["value"] for p in self.meta["parameters"]}


def group_by_base(scalars: dict) -> dict:
    """{'b[1]': x, 'b[2]': y, 'K[1,1]': ...} -> {'b': (x, y), 'K': ((..), ..)}: scalars
    under FMI structured names grouped by base name; numpy columns stack to (rows, n) arrays."""
    out, indexed = {}, {}
    for name, value in scalars.items():
        m = _INDEX.match(name)
        if m is None:
            out[name] = value
        else:
            indexed.setdefault(m["base"], []).append((tuple(int(i) for i in m["idx"].split(",")), value))
    for base, items in indexed.items():
        items.sort(key=lambda it: it[0])
        values = [v for _, v in items]
        if isinstance(values[0], np.ndarray):
            out[base] = np.column_stack(values)
        elif len(items[0][0]) == 2:
            cols = max(i[1] for i, _ in items)
            out[base] = tuple(tuple(values[r:r + cols]) for r in range(0, len(values), cols))
        else:
            out[base] = tuple(values)
    return out
