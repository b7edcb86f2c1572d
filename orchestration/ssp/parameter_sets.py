"""The two reference spacecraft as SSP parameter sets (ssp/CONASAT_*.ssv, ssp/Goliat_*.ssv).

One set holds bare variable names (as SSP intends for a set bound to a component, and as
libcosim requires); the SSP generator writes it as one file per component holding the names
that component declares (libcosim warns about any other). A name declared by several components (the plant's truth inertia J_B and the flight
software's onboard J_B, the wheel data, the epoch) means the same physical quantity there, so
one number serves both; a scenario that wants onboard knowledge to differ from the truth
overrides `adcs_fsw.J_B[1,1]`, say. Values are base names -> scalar / tuple / tuple of rows.
"""
from __future__ import annotations

from fmus.common.conasat import CONASAT
from fmus.common.goliat import GOLIAT

# The CONASAT orbit's eclipses, measured with the project's orbit, sun and shadow models
# (illumination crossing 0.5): (start s, duration s). 2124 s is the longest eclipse this orbit
# has (sun in the orbit plane), and the J2 period (5826.2 s) fixes the spacing.
CONASAT_ECLIPSES = ((2238.8, 2124.0), (8064.9, 2124.0), (13891.1, 2123.9))

PARAMETER_SETS: dict[str, dict[str, object]] = {
    # Carrara et al.: CONASAT 8U, every value the interface tables' default
    "CONASAT": dict(CONASAT),
    # Dumitriu and Secară: Goliat 1U
    "Goliat": dict(GOLIAT),
}
