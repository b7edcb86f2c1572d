"""Sun vector and eclipse from the six coarse-sun-sensor currents (seed 001 sec. 3.3).

Each sensor k with outward unit normal n_k (body axes) gives a normalised current
I_k = max(0, n_k . s) (cosine law, 1 at normal incidence), s the unit sun vector. Over the lit
sensors (I_k > 0) this is linear, N_lit s = I_lit, and s is its least-squares solution,
normalised (seed eq. 22 normalises the same way):

    s = (N_lit^T N_lit)^-1 N_lit^T I_lit / |...|.

For the default cube arrangement (+x, -x, +y, -y, +z, -z) at most one sensor of each opposite
pair is lit, and a pair with neither lit has n . s <= 0 for both normals, i.e. a zero sun
component along that axis. The least-squares solution is then exact and reduces to

    s = (I1 - I2, I3 - I4, I5 - I6) / |...|,

valid with any number of lit faces. For other arrangements the lit normals must span three
dimensions (the determinant of N_lit^T N_lit is checked); otherwise the vector is invalid.
Eclipse: the sum of the currents is below `min_current` (albedo is not modelled).
"""
from __future__ import annotations

import math

from ..common import rotation as rot

CUBE_NORMALS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))

_INVALID = ((0.0, 0.0, 0.0), False)
# det(N^T N) below this (unit normals: 1 for three orthogonal ones) means the lit sensors do not
# pin down three directions
_MIN_GRAM_DET = 1e-6


def _total(css_I) -> float:
    """Sum of the six currents, left to right (as fsw_kernel.c adds them)."""
    i1, i2, i3, i4, i5, i6 = css_I
    return i1 + i2 + i3 + i4 + i5 + i6


def eclipse(css_I, min_current: float) -> bool:
    """True when the sensors see no sun: sum of the normalised currents below `min_current`."""
    return _total(css_I) < min_current


def sun_vector(css_I, normals=CUBE_NORMALS, min_current: float = 0.1):
    """(s_B, valid): unit sun vector in body axes from the currents, or ((0, 0, 0), False)."""
    if _total(css_I) < min_current:
        return _INVALID
    if normals is CUBE_NORMALS or tuple(map(tuple, normals)) == CUBE_NORMALS:
        i1, i2, i3, i4, i5, i6 = css_I
        s = ((i1 if i1 > 0.0 else 0.0) - (i2 if i2 > 0.0 else 0.0),
             (i3 if i3 > 0.0 else 0.0) - (i4 if i4 > 0.0 else 0.0),
             (i5 if i5 > 0.0 else 0.0) - (i6 if i6 > 0.0 else 0.0))
    else:
        s = _least_squares(css_I, normals)
        if s is None:
            return _INVALID
    x, y, z = s
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        return _INVALID
    return (x / n, y / n, z / n), True


def _least_squares(css_I, normals):
    """Normal-equation solution over the lit sensors, None when they span fewer than 3 axes."""
    g = [[0.0] * 3 for _ in range(3)]
    r = [0.0, 0.0, 0.0]
    for c, nk in zip(css_I, normals):
        if c > 0.0:
            for i in range(3):
                r[i] += nk[i] * c
                for j in range(3):
                    g[i][j] += nk[i] * nk[j]
    gram = (tuple(g[0]), tuple(g[1]), tuple(g[2]))
    (a, b, c), (d, e, f), (gg, h, i) = gram
    det = a * (e * i - f * h) - b * (d * i - f * gg) + c * (d * h - e * gg)
    if det < _MIN_GRAM_DET:
        return None
    return rot.mv(rot.inv3(gram), tuple(r))
