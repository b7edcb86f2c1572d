"""The sensor suite's model core: six sampled sensors fed by the plant's truth.

Each sensor samples at its own instants t0 + k T (sensor.py), holds its output between
samples, and draws its noise from its own stream spawned from `seed` (noise.py). The
equations are in the sensor modules and README.md. Delays: a step from t to t + h takes
the instants in [t, t + h) with the inputs held at their values at t, so a sample taken at
an instant that is a communication point uses the truth at that very instant.

The step runs in the compiled kernel sensors_kernel.c when it is there (kernel.py; the same
bits as the Python below, which runs otherwise, and which the kernel hands anything rare to).
"""
from __future__ import annotations

from ..common import kernels
from ..common.interface import InputError
from . import checks, kernel, noise
from .gnss import Gnss
from .gyro import Gyro
from .magnetometer import Magnetometer
from .sensor import check_fault
from .star_tracker import StarTracker
from .sun_sensors import SunSensors
from .tachometer import Tachometers

_FAULT_INPUTS = ("gyro_fault", "mag_fault", "css_fault", "gnss_fault", "tach_fault", "st_fault")


class SensorsModel(kernels.KernelState):
    def __init__(self, params: dict, t0: float, inputs: dict):
        gens = noise.spawn_generators(checks.seed(params))
        self.gyro = Gyro(params, t0, gens)
        self.mag = Magnetometer(params, t0, gens)
        self.css = SunSensors(params, t0, gens)
        self.gnss = Gnss(params, t0, gens)
        self.tach = Tachometers(params, t0, gens)
        self.st = StarTracker(params, t0, gens)
        self.sensors = [self.gyro, self.mag, self.css, self.gnss, self.tach]
        if self.st.on:
            self.sensors.append(self.st)
        self._check(inputs)
        # the outputs at t0 preview sample 0 with the initial inputs; the first step takes
        # sample 0 again (same noise row) with the inputs at t0
        for s in self.sensors:
            s.update(0, inputs, inputs[s.fault_input])
        self.kernel = self._bind_kernel()

    def _bind_kernel(self):  # while it runs, the clocks and outputs are the kernel's
        return kernel.attach(self)

    def outputs(self) -> dict:
        if self.kernel is not None:
            self.kernel.to_model(self)
        g = self.gnss
        return {"gyro_w_B": self.gyro.out, "mag_B_B": self.mag.out, "css_I": self.css.out,
                "gnss_r_I": g.out[0], "gnss_v_I": g.out[1], "gnss_valid": g.valid,
                "tach_w_wheel": self.tach.out, "st_q_BI": self.st.out, "st_valid": self.st.valid}

    def step(self, t: float, h: float, inputs: dict) -> dict:
        self._sample(t + h, inputs)
        return self.outputs()

    def step_flat(self, t: float, h: float, inputs: dict) -> list:
        """step() with every output scalar in one list, in the interface's order (the FMU
        adapter's fast path, model_core.ModelCore._step)."""
        k = self.kernel
        if k is not None:
            flat = k.step(t + h, inputs)
            if flat is not None:
                return flat
            self._hand_back(k, t + h, inputs)
        else:
            self._sample_python(t + h, inputs)
        return self._held_outputs()

    def _held_outputs(self) -> list:
        g, st = self.gnss, self.st
        return [*self.gyro.out, *self.mag.out, *self.css.out, *g.out[0], *g.out[1], g.valid,
                *self.tach.out, *st.out, st.valid]

    # the fused loop (orchestration/fused_loop.c) steps the kernel itself: sens_fused_step
    def fused(self, h: float):
        """(C step, its context), or None without a kernel."""
        return None if self.kernel is None else self.kernel.fused()

    def fused_resolve(self, rc: int, t: float, h: float, inputs):
        """sens_fused_step's rc: a noise block (None: go on in C), or the step given back to
        the Python (its outputs, as step_flat's); `inputs()` gives the step's inputs."""
        k = self.kernel
        if rc > 0:
            k.refill(rc)
            return None
        k.handback = rc
        self._hand_back(k, t + h, inputs())
        return self._held_outputs()

    def _sample(self, t_end: float, inputs: dict):
        """Every sensor's samples before t_end (the kernel's, or the Python's)."""
        k = self.kernel
        if k is None:
            self._sample_python(t_end, inputs)
        elif k.step(t_end, inputs) is None:
            self._hand_back(k, t_end, inputs)

    def _hand_back(self, k, t_end: float, inputs: dict):
        """The kernel gave the step back: the Python runs it (all of it, or the updates from
        the sensor where the kernel stopped) and raises where it raises; then a new kernel
        starts from the Python's state."""
        k.to_model(self, lists=True)
        self.kernel = None
        try:
            if k.handback == kernel.FALLBACK:
                self._sample_python(t_end, inputs)
            else:
                w = k.ws
                for i in range(w.cur, w.n_sensors):
                    s, k_i = self.sensors[i], w.k[i]
                    if k_i >= 0:
                        s.next = k_i + 1  # what last_sample commits (done for cur already)
                        s.update(k_i, inputs, inputs[s.fault_input])
        finally:
            self.kernel = self._bind_kernel()

    def _sample_python(self, t_end: float, inputs: dict):
        """Every sensor's samples before t_end, in Python (the kernel's reference)."""
        self._check(inputs)
        for s in self.sensors:
            k = s.last_sample(t_end)
            if k >= 0:
                s.update(k, inputs, inputs[s.fault_input])

    def _check(self, u: dict):
        """Domain checks beyond finiteness (which the FMI adapter checks for every Real)."""
        for name in _FAULT_INPUTS:
            check_fault(name, u[name])
        s = u["sun_B"]
        if abs(s[0] * s[0] + s[1] * s[1] + s[2] * s[2] - 1.0) > 2.0 * checks.UNIT_TOL:
            raise InputError("sun_B", s, f"a unit vector (| |s| - 1 | <= {checks.UNIT_TOL:g})")
        a = u["illumination"]
        if not 0.0 <= a <= 1.0:
            raise InputError("illumination", a, "in [0, 1]")
        if self.st.on:
            q = u["q_BI"]
            if abs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) > 2.0 * checks.UNIT_TOL:
                raise InputError("q_BI", q, f"a unit quaternion (| |q| - 1 | <= {checks.UNIT_TOL:g})")
