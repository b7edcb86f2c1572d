"""Choose the CONASAT epoch and RAAN so that the nominal run's eclipses fall where Carrara et al.
report them (begin near 2240, 8065 and 13890 s, about 2130 s long): `python -m
orchestration.validation.eclipse_fit` prints the fit and the eclipse times it gives.

Eclipse times come from the plant's own model (its C core alone, fmus/core.py: the two-body +
J2 orbit, the sun and the conical shadow of fmus/common), its illumination output sampled every
`dt` and the crossing of 0.5 (mid-penumbra) located by linear interpolation.

Geometry of the start guess: 2130 s is the longest eclipse of a 630 km circular orbit, so the
sun lies in the orbit plane (beta = 0); a first entry at 2240 s then puts the sun at argument of
latitude u_s ~ 24 deg (entry at u_s + 180 deg - asin(R/a)), so the sun's declination is
asin(sin i sin u_s) ~ 9.9 deg: mid-April (or late August). The fit then refines the epoch and
RAAN on the eclipse starts and durations.
"""
from __future__ import annotations

from datetime import datetime, timedelta, timezone

import numpy as np
from scipy.optimize import least_squares

from fmus.core import Core

TARGET_STARTS = (2240.0, 8065.0, 13890.0)
TARGET_DURATION = 2130.0


def illumination_history(epoch_utc: str, a: float, e: float, i_deg: float, raan_deg: float,
                         argp_deg: float, nu_deg: float, stop: float = 18000.0, dt: float = 2.0):
    """(t, illumination) sampled every dt from 0 to stop."""
    plant = Core.load("Plant")
    plant.initialize(values={"epoch_utc": epoch_utc, "orbit_a": a, "orbit_e": e, "orbit_i_deg": i_deg,
                             "orbit_raan_deg": raan_deg, "orbit_argp_deg": argp_deg, "orbit_nu_deg": nu_deg})
    n = int(round(stop / dt))
    t = np.arange(n + 1) * dt
    illum = np.empty(n + 1)
    for k in range(n + 1):
        if k:
            plant.step(t[k - 1], dt)
        illum[k] = plant.get("illumination")
    return t, illum


def eclipse_intervals(t, illum, level: float = 0.5) -> list[tuple[float, float]]:
    """(start, end) of each complete interval with illumination < level."""
    from orchestration.analysis.kpi import intervals_below
    return [(iv["start_s"], iv["end_s"]) for iv in intervals_below(t, illum, level)
            if iv["start_s"] is not None and iv["end_s"] is not None]


def iso(epoch: datetime) -> str:
    return epoch.astimezone(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def fit(a: float, i_deg: float, day0: str = "2026-04-15T00:00:00Z", raan0: float = 0.0):
    """(epoch ISO string, RAAN deg, eclipses) minimising the misfit of starts and durations."""
    base = datetime.strptime(day0, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=timezone.utc)

    def eclipses(x):
        epoch = iso(base + timedelta(hours=float(x[0])))
        t, il = illumination_history(epoch, a, 0.0, i_deg, float(x[1]), 0.0, 0.0, dt=5.0)
        return eclipse_intervals(t, il)

    def residual(x):
        ecl = eclipses(x)
        if len(ecl) < 3:
            return np.full(6, 1e4)
        return np.array([*(s - ts for (s, _), ts in zip(ecl, TARGET_STARTS)),
                         *((e - s - TARGET_DURATION) for s, e in ecl[:3])])

    # coarse scan of RAAN (the sun's in-plane phase), then a local least-squares refinement
    best = min(((float(np.sum(residual([0.0, r]) ** 2)), r) for r in np.arange(0.0, 360.0, 10.0)))
    sol = least_squares(residual, [0.0, best[1]], x_scale=[24.0, 10.0], diff_step=[1e-3, 1e-3])
    hours = round(float(sol.x[0]) * 60.0) / 60.0          # whole minutes
    raan = round(float(sol.x[1]), 2)
    epoch = iso(base + timedelta(hours=hours))
    return epoch, raan, eclipses([hours, raan])


def main() -> int:
    from orchestration.ssp.parameter_sets import PARAMETER_SETS
    cs = PARAMETER_SETS["CONASAT"]
    epoch, raan, ecl = fit(cs["orbit_a"], cs["orbit_i_deg"])
    print(f"epoch_utc = {epoch!r}, orbit_raan_deg = {raan}")
    t, il = illumination_history(epoch, cs["orbit_a"], cs["orbit_e"], cs["orbit_i_deg"], raan,
                                 cs["orbit_argp_deg"], cs["orbit_nu_deg"], dt=1.0)
    for s, e in eclipse_intervals(t, il):
        print(f"eclipse {s:8.1f} s to {e:8.1f} s, {e - s:6.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
