"""The FMI 2.0 co-simulation adapter shared by every FMU: a pythonfmu slave driven by an
`Interface` table and a model core.

It copies parameters into the model at initialisation, inputs in and outputs out at each
step, and turns every error into an FMI status with a log message. Values live in one flat
list indexed by value reference, so getReal/setReal are list look-ups, not per-variable
Python getters. The modelDescription is written here from the interface table, with unit
definitions and a complete ModelStructure (pythonfmu's own omits InitialUnknowns and units).
"""
from __future__ import annotations

import math
import sys
import threading
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from . import kernels
from .interface import FmuError, Interface
from .model_core import ModelCore

GENERATION_TOOL = "cubesat-adcs-fmus (pythonfmu 0.7.0)"

# Every unit the project declares, as FMI 2.0 base-unit exponents and a factor to SI.
_DEG = math.pi / 180.0
UNITS: dict[str, dict[str, float]] = {
    "s": {"s": 1}, "m": {"m": 1}, "km": {"m": 1, "factor": 1000.0}, "kg": {"kg": 1},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "m2": {"m": 2}, "m3/s2": {"m": 3, "s": -2},
    "kg/m3": {"kg": 1, "m": -3}, "kg.m2": {"kg": 1, "m": 2},
    "rad": {"rad": 1}, "deg": {"rad": 1, "factor": _DEG},
    "rad/s": {"rad": 1, "s": -1}, "deg/s": {"rad": 1, "s": -1, "factor": _DEG},
    "deg/h": {"rad": 1, "s": -1, "factor": _DEG / 3600.0},
    "rpm": {"rad": 1, "s": -1, "factor": 2.0 * math.pi / 60.0},
    "rad/s2": {"rad": 1, "s": -2}, "rad/s/s": {"rad": 1, "s": -2},
    "rad/sqrt(s)": {"rad": 1, "s": -0.5}, "rad/s/sqrt(s)": {"rad": 1, "s": -1.5},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "N.m.s": {"kg": 1, "m": 2, "s": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1}, "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/(rad.s)": {"kg": 1, "m": 2, "s": -3, "rad": -1},
    "N.m.s/rad/s": {"kg": 1, "m": 2, "s": -1, "rad": -1}, "N.m.s2": {"kg": 1, "m": 2},
    "A.m2": {"A": 1, "m": 2}, "A.m2/T": {"A": 2, "m": 2, "s": 2, "kg": -1},
    "A.m2.s": {"A": 1, "m": 2, "s": 1}, "A.m2.s/T": {"A": 2, "m": 2, "s": 3, "kg": -1}, "A.m2/(N.m.s)": {"A": 1, "kg": -1, "s": 1},
    "T": {"kg": 1, "s": -2, "A": -1}, "nT": {"kg": 1, "s": -2, "A": -1, "factor": 1e-9},
    "T/s": {"kg": 1, "s": -3, "A": -1}, "T/(A.m2)": {"kg": 1, "m": -2, "s": -2, "A": -2}, "Hz": {"s": -1}, "1/s": {"s": -1},
    "arcsec": {"rad": 1, "factor": _DEG / 3600.0}, "W/m2": {"kg": 1, "s": -3},
    "J": {"kg": 1, "m": 2, "s": -2}, "rad2": {"rad": 2}, "rad2/s2": {"rad": 2, "s": -2}, "rad2/s3": {"rad": 2, "s": -3},
}
_BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset")

_FMI_STATUS = {"warning": Fmi2Status.warning, "error": Fmi2Status.error}


def _num(x) -> str:
    return repr(float(x)) if isinstance(x, float) else str(x)


def model_description(interface: Interface, model_identifier: str, guid: str, date: str,
                      version: str, default_experiment: dict | None = None) -> Element:
    """The complete FMI 2.0 modelDescription element for `interface`."""
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": interface.model_name, "guid": guid,
        "description": interface.description, "version": version,
        "generationTool": GENERATION_TOOL, "generationDateAndTime": date,
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier,
        "needsExecutionTool": "true",  # a Python >= 3.11 interpreter with numpy on the host
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true"})
    units = SubElement(root, "UnitDefinitions")
    for name in interface.units():
        if name not in UNITS:
            raise ValueError(f"{interface.model_name}: unit {name!r} missing from fmus.common.fmi.UNITS")
        base = UNITS[name]
        u = SubElement(units, "Unit", {"name": name})
        # FMI 2.0 exponents are integers: a unit such as rad/sqrt(s) is declared by name only
        if all(float(base[k]).is_integer() for k in base if k not in ("factor", "offset")):
            SubElement(u, "BaseUnit", {k: _num(base[k]) for k in _BASE_ORDER if k in base})
    cats = SubElement(root, "LogCategories")
    for cat, text in Fmi2Slave.log_categories.items():
        SubElement(cats, "Category", {"name": cat, "description": text})
    if default_experiment:
        SubElement(root, "DefaultExperiment", {k: _num(v) for k, v in default_experiment.items()})
    variables = SubElement(root, "ModelVariables")
    outputs = []
    for vr, (name, var, k) in enumerate(interface.scalars):
        attrs = {"name": name, "valueReference": str(vr), "description": var.description,
                 "causality": var.causality, "variability": var.variability}
        typed = {}
        if var.causality == "output":
            attrs["initial"] = "calculated"
            outputs.append(vr + 1)
        else:
            if var.causality == "parameter":
                attrs["initial"] = "exact"
            start = var.flat_start()[k]
            typed["start"] = (str(start).lower() if var.type == "Boolean" else
                              repr(float(start)) if var.type == "Real" else str(start))
        if var.type == "Real" and var.unit:
            typed["unit"] = var.unit
        sv = SubElement(variables, "ScalarVariable", attrs)
        SubElement(sv, var.type, typed)
    structure = SubElement(root, "ModelStructure")
    for tag in ("Outputs", "InitialUnknowns"):
        node = SubElement(structure, tag)
        for index in outputs:
            SubElement(node, "Unknown", {"index": str(index)})
    return root


def _hand_over(values: list):
    """Give the value list to our native loader if it asked for it in this thread
    (fmus/native/fmi2_loader.c, "fast variable access"); any other host asks nothing."""
    requests = getattr(sys, "_adcs_fmu_values", None)
    me = threading.get_ident()
    if requests is not None and requests.get(me) is False:
        requests[me] = values


class AdcsSlave(ModelCore, Fmi2Slave):
    """Base of the three FMU slaves. A subclass sets `interface` and `model_class` only
    (the model-core contract is in model_core.ModelCore)."""

    fmu_version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        kernels.add_instance(self.resources)
        self.description = self.interface.description
        self._setup_core()
        self._start_time = 0.0
        self._init_outputs_stale = False  # outputs to recompute before a get in initialisation mode

    # ---------------------------------------------------------------- model description
    def to_xml(self, model_options=None) -> Element:
        return model_description(self.interface, type(self).__name__, str(self.guid),
                                 "1970-01-01T00:00:00Z", self.fmu_version)

    # ---------------------------------------------------------------- errors
    def _fail(self, err: Exception, where: str):
        """Log the cause and raise: the FMU binary turns the exception into an FMI status."""
        msg = self._failure_message(err, where)
        self.log(msg, Fmi2Status.error)
        raise FmuError(msg) from None

    # ---------------------------------------------------------------- life cycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start_time = float(start_time)

    def enter_initialization_mode(self):
        self._init_outputs_stale = True

    def exit_initialization_mode(self):
        try:
            self.model = self._build_model(self._start_time)
            self._scatter(self.model.outputs())
            self._check_outputs("at initialisation")
        except Exception as err:  # noqa: BLE001 - every error becomes an FMI status
            self._fail(err, "initialisation")
        self._init_outputs_stale = False
        _hand_over(self.values)

    def _refresh_init_outputs(self):
        """Outputs read in initialisation mode are those of the parameters and inputs set so
        far (importers such as libcosim propagate them between components before
        exitInitializationMode). A model that cannot be built yet keeps its start values:
        exitInitializationMode reports the cause."""
        self._init_outputs_stale = False
        try:
            self._scatter(self._build_model(self._start_time).outputs())
        except Exception:  # noqa: BLE001 - reported at exitInitializationMode
            pass

    def do_step(self, current_time, step_size):
        try:
            if self.model is None:
                raise FmuError("doStep called before initialisation")
            if not 0.0 < step_size < math.inf:
                raise FmuError(f"communication step size {step_size!r} s must be a finite number > 0")
            self._check_inputs()
            self._step(current_time, step_size)
            self._check_outputs(current_time)
        except Exception as err:  # noqa: BLE001
            self._fail(err, f"doStep at t = {current_time!r} s")
        return True

    # ---------------------------------------------------------------- fast variable access
    # After initialisation our native loader serves these from the value list itself
    # (_hand_over): get and set must stay plain indexing of self.values there.
    def get_real(self, vrs):
        if self._init_outputs_stale:
            self._refresh_init_outputs()
        v = self.values
        return [v[i] for i in vrs]

    get_integer = get_boolean = get_string = get_real

    def set_real(self, vrs, values):
        v = self.values
        for i, x in zip(vrs, values):
            v[i] = x
        if self.model is None:
            self._init_outputs_stale = True

    set_integer = set_boolean = set_string = set_real

    # ---------------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        return self._dump_state(self._start_time)

    def _set_fmu_state(self, state):
        self._start_time = self._load_state(state)
