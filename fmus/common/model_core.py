"""What the FMI 2.0 and FMI 3.0 adapters (fmi.py, fmi3.py) share, with no FMI import: the flat
value list indexed by the interface table, building the model core from its parameters, the
finiteness checks, the per-step copies into and out of the model, and error messages.
"""
from __future__ import annotations

import math
import operator
import pickle
import traceback

from .interface import FmuError, InputError, Interface, ParameterError


def _plan(compiled) -> list[tuple[str, int | slice | tuple[slice, ...], int]]:
    """(name, where in the value list, kind) per variable, for the per-step copies: kind 0 a
    scalar at an index, 1 a vector at a slice, 2 a matrix at one slice per row."""
    plan = []
    for name, var, sl in compiled:
        if not var.shape:
            plan.append((name, sl.start, 0))
        elif len(var.shape) == 1:
            plan.append((name, sl, 1))
        else:
            cols = var.shape[1]
            plan.append((name, tuple(slice(r, r + cols) for r in range(sl.start, sl.stop, cols)), 2))
    return plan


def _getters(compiled) -> list[tuple[str, object]]:
    """(name, reader of the value list) per variable, for the per-step gather: a scalar, a
    tuple (operator.itemgetter of several indices builds it in C) or a tuple of row tuples."""
    getters = []
    for name, var, sl in compiled:
        if not var.shape:
            get = operator.itemgetter(sl.start)
        elif var.size == 1:  # itemgetter of one index gives no tuple
            get = (lambda i: lambda v: (v[i],))(sl.start)
        elif len(var.shape) == 1:
            get = operator.itemgetter(*range(sl.start, sl.stop))
        else:
            cols = var.shape[1]
            rows = [operator.itemgetter(*range(r, r + cols)) if cols > 1 else (lambda i: lambda v: (v[i],))(r)
                    for r in range(sl.start, sl.stop, cols)]
            get = (lambda rows: lambda v: tuple([row(v) for row in rows]))(rows)
        getters.append((name, get))
    return getters


def _runs(indices: list[int]) -> list[slice]:
    """Sorted indices as the fewest slices of consecutive ones."""
    runs = []
    for i in sorted(indices):
        if runs and runs[-1].stop == i:
            runs[-1] = slice(runs[-1].start, i + 1)
        else:
            runs.append(slice(i, i + 1))
    return runs


class ModelCore:
    """Mixed into an adapter whose subclass sets `interface` and `model_class`.

    `model_class(params, t0, inputs)` validates its parameters (raising ParameterError) and
    builds the model; `outputs()` gives the outputs at the start time; `step(t, h, inputs)`
    advances from t to t + h with inputs held and returns the outputs at t + h. A model may
    also have `step_flat(t, h, inputs)`: step() with the outputs as one list of every output
    scalar in the interface's order (Interface.flatten_outputs), written with one slice.
    """

    interface: Interface
    model_class: type

    def _setup_core(self):
        itf = self.interface
        self.values = itf.start_values()
        self.model = None
        self._params = itf.compile("parameter")
        self._inputs = itf.compile("input")
        self._outputs = itf.compile("output")
        self._real_inputs = [(n, s) for n, v, s in self._inputs if v.type == "Real"]
        self._real_outputs = [(n, s) for n, v, s in self._outputs if v.type == "Real"]
        self._real_input_runs = _runs([i for _, s in self._real_inputs for i in range(s.start, s.stop)])
        self._output_runs = _runs([i for _, _, s in self._outputs for i in range(s.start, s.stop)])
        self._input_getters = _getters(self._inputs)
        self._output_plan = _plan(self._outputs)
        # the outputs' place in the value list, when they sit together (for step_flat)
        span = slice(self._outputs[0][2].start, self._outputs[-1][2].stop) if self._outputs else None
        self._output_span = span if span and len(self._output_runs) == 1 else None

    def _failure_message(self, err: Exception, where: str) -> str:
        if isinstance(err, FmuError):
            return f"{self.instance_name}: {err}"
        # a bug: keep the traceback in the log, never let it reach the host as a crash
        return f"{self.instance_name}: internal error in {where}: {err!r}\n{traceback.format_exc()}"

    def _parameters(self) -> dict:
        v = self.values
        params = {}
        for name, var, sl in self._params:
            flat = v[sl]
            if var.type == "Real":
                for x in flat:
                    if not math.isfinite(x):
                        raise ParameterError(name, var.group(flat), "finite numbers")
            params[name] = var.group(flat)
        return params

    def _build_model(self, start_time: float):
        params = self._parameters()
        self._check_inputs()
        return self.model_class(params, start_time, self._gather())

    def _check_inputs(self):
        """Real inputs must be finite; the sum is the fast path, as in _check_outputs."""
        v = self.values
        if math.isfinite(sum([sum(v[sl]) for sl in self._real_input_runs])):
            return
        for name, sl in self._real_inputs:
            for x in v[sl]:
                if not math.isfinite(x):
                    raise InputError(name, x)

    def _check_outputs(self, where: str | float):
        """No silent NaN: a model that overflowed or diverged fails with the first non-finite
        output named. A sum over the outputs (Integer and Boolean ones are finite) is the fast
        path, as NaN and inf propagate into it; only a non-finite sum, which finite but huge
        values can also give, is checked element by element. `where` is a text, or the time
        of the doStep (formatted only for the message)."""
        v = self.values
        if math.isfinite(sum([sum(v[sl]) for sl in self._output_runs])):
            return
        if not isinstance(where, str):
            where = f"after doStep at t = {where!r} s"
        for name, sl in self._real_outputs:
            for x in v[sl]:
                if not math.isfinite(x):
                    raise FmuError(f"output {name} = {x!r} is not finite {where}: the model overflowed or "
                                   "diverged (check the parameters, the inputs and the step size)")

    def _step(self, t: float, h: float):
        """The model's step from t to t + h, its outputs into the value list."""
        step_flat = getattr(self.model, "step_flat", None)
        if step_flat is not None and self._output_span is not None:
            self.values[self._output_span] = step_flat(t, h, self._gather())
        else:
            self._scatter(self.model.step(t, h, self._gather()))

    def _gather(self) -> dict:
        """The inputs as the model sees them (Var.group's values, in table order)."""
        v = self.values
        return {name: get(v) for name, get in self._input_getters}

    def _scatter(self, outputs: dict):
        v = self.values
        for name, at, kind in self._output_plan:
            if kind == 2:
                for r, row in zip(at, outputs[name]):
                    v[r] = row
            else:
                v[at] = outputs[name]

    # ---------------------------------------------------------------- FMU state
    # The whole model (integrator, filter covariance, controller integrators, mode timers,
    # noise generators) pickles; the state is bytes already, so serialising is the identity.
    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return state

    @staticmethod
    def _fmu_state_from_bytes(state) -> bytes:
        return bytes(state)

    def _dump_state(self, clock: float) -> bytes:
        return pickle.dumps((self.values, self.model, clock), protocol=5)

    def _load_state(self, state) -> float:
        values, self.model, clock = pickle.loads(state)
        self.values[:] = values
        return clock
