"""What `make build` leaves that the orchestrator's and the system tests run: the three FMUs in
build/fmus (the orchestrator's FMU_DIR), and the skip mark of the tests that need them."""
import pytest

from orchestration.ssp import generate as ssp_gen
from orchestration.ssp.package import FMU_DIR

HAVE_FMUS = all((FMU_DIR / f"{c.model_identifier}.fmu").exists() for c in ssp_gen.COMPONENTS)
needs_fmus = pytest.mark.skipif(not HAVE_FMUS, reason="build/fmus lacks an FMU: run `make build`")
