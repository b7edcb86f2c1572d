"""Every unit the project declares, as FMI base-unit exponents and a factor to SI: the
modelDescriptions' UnitDefinitions, the SSP's and the contract checker's unit comparison."""
import math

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
    "T2": {"kg": 2, "s": -4, "A": -2},
    "T/s": {"kg": 1, "s": -3, "A": -1}, "T/(A.m2)": {"kg": 1, "m": -2, "s": -2, "A": -2}, "Hz": {"s": -1}, "1/s": {"s": -1},
    "arcsec": {"rad": 1, "factor": _DEG / 3600.0}, "W/m2": {"kg": 1, "s": -3},
    "J": {"kg": 1, "m": 2, "s": -2}, "rad2": {"rad": 2}, "rad2/s2": {"rad": 2, "s": -2}, "rad2/s3": {"rad": 2, "s": -3},
}
BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset")
