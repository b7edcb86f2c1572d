"""Six coarse sun sensors (photocells), one per face, with seed 001 eq. 21's
multiplicative noise applied to each cell's current:

    c_j = n_j . s_B(t_k)                             (cosine of the sun's incidence angle)
    I_j = c_j a (1 + tau_j)   if c_j > 0 and c_j >= cos(fov),   else 0
    I_j = max(0, I_j)                                 (a cell gives no negative current)

n_j = row j of `css_normals_B` (unit, default +x, -x, +y, -y, +z, -z), a = `illumination`
(1 sunlight, 0 umbra, the visible fraction of the solar disc in penumbra), fov =
`css_fov_deg` (the half angle beyond which the housing shades the cell; above 90 deg the
cosine law's own zero is the limit), tau_j ~ N(0, sigma_tau^2), sigma_tau = `css_noise`.
I_j = 1 means the full sun on the normal. Seed 001 prints sigma_tau as "0.5 deg/h", which
is no unit for a relative noise: sigma_tau = 0.01 is used instead (README: it gives at most
0.47 deg RMS error in the sun vector of eq. 22, the seed's "0.5 deg"). Turning the currents
into a sun vector (eq. 22) is the flight software's job.
"""
from __future__ import annotations

import math

from ..common.interface import ParameterError
from . import checks
from .noise import GaussianStream
from .sensor import BIAS_JUMP, NOISE_INCREASE, Sensor

N_CSS = 6


class SunSensors(Sensor):
    prefix = "css"
    zero = (0.0,) * N_CSS

    def __init__(self, p: dict, t0: float, gens: dict):
        super().__init__(p, t0)
        self.normals = tuple(checks.unit_vector(f"css_normals_B[{j},:]", n)
                             for j, n in enumerate(p["css_normals_B"], 1))
        self.sigma = checks.non_negative(p, "css_noise")
        fov = float(p["css_fov_deg"])
        if not 0.0 < fov <= 180.0:
            raise ParameterError("css_fov_deg", fov, "(0, 180] deg")
        self.cos_fov = math.cos(math.radians(fov))
        self.fault_bias = float(p["css_fault_bias"])
        self.white = GaussianStream(gens["css"], N_CSS)

    def measure(self, k: int, u: dict, code: int):
        sx, sy, sz = u["sun_B"]
        a = u["illumination"]
        s = self.sigma * self.noise_factor if code == NOISE_INCREASE else self.sigma
        n = self.white.row(k)
        cos_fov = self.cos_fov
        out = []
        for j, (nx, ny, nz) in enumerate(self.normals):
            c = nx * sx + ny * sy + nz * sz
            i = c * a * (1.0 + s * n[j]) if c > 0.0 and c >= cos_fov else 0.0
            if code == BIAS_JUMP:
                i += self.fault_bias
            out.append(i if i > 0.0 else 0.0)
        return tuple(out)
