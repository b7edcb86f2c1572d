"""Put another FMU into one component's socket of a loaded system: `adcs-cosim run SCENARIO
--replace sensors=Vendor.fmu`, a scenario's `[replace]` table, `run_scenario(replace=...)`.

The SSP is read and checked as it is first (orchestration.ssp.system); then, per replacement:
  1. the contract checker runs (orchestration.ssp.contract: every connector of our interface
     table, causality, type, unit, and a short run of the FMU alone in a child process); a
     misfit is refused with the checker's report;
  2. a connector the checker calls convertible (another unit of the same dimension) is
     refused as well: this orchestrator passes values as they are, it applies no SSP unit
     conversion;
  3. the component's FMU becomes the replacement; connections, recording and events address
     its variables by name, as they did ours.
The parameter set's and the scenario's values for variables the replacement lacks are
skipped, each skip one warning line (orchestration.api.start_values); the other components
are untouched.
"""
from __future__ import annotations

from pathlib import Path

from fmpy import read_model_description

from orchestration.engine.safe_archive import safe_extract
from orchestration.errors import SspError
from orchestration.ssp import contract
from orchestration.ssp.system import ComponentInfo


class ContractRefused(SspError):
    """A replacement that does not fit its socket; `report` is the contract checker's."""

    def __init__(self, message: str, report):
        super().__init__(message)
        self.report = report


def swap_component(system, component: str, fmu) -> contract.ContractReport:
    """Replace `component`'s FMU in `system` by the file `fmu`; returns the contract report."""
    if component not in system.components or component not in contract.COMPONENTS:
        raise SspError(f"--replace {component}=...: no component {component!r} to replace "
                       f"(components: {', '.join(system.components)})")
    path = Path(fmu)
    if not path.is_file():
        raise SspError(f"replacement for {component}: {path} is not a file")
    report = contract.check_contract(component, path)
    if not report.ok:
        raise ContractRefused(f"{path} does not fit the {component} socket, not swapped in:\n"
                              f"{report.format()}", report)
    if report.conversions:
        raise ContractRefused(
            f"{path} fits the {component} socket only through unit conversions, which this "
            "orchestrator does not apply (it passes values as they are): "
            + "; ".join(map(str, report.conversions)), report)
    md = read_model_description(str(path), validate=False)
    unzip = safe_extract(path, system.scratch() / "replaced" / component)
    system.components[component] = ComponentInfo(component, str(path), path, unzip, md,
                                                  {v.name: v for v in md.modelVariables})
    system.replaced[component] = report
    return report


def apply(system, replace: dict) -> None:
    """Swap in every replacement of `replace` (component -> FMU file)."""
    for component, fmu in replace.items():
        swap_component(system, component, fmu)


def lacks(system, qualified: str) -> bool:
    """True if `component.variable` names a replaced component that has no such variable
    (nor vector of that name): the value is skipped with a warning, not an error."""
    comp, _, var = qualified.partition(".")
    if comp not in system.replaced:
        return False
    names = system.components[comp].variables
    return var not in names and not any(n.startswith(var + "[") for n in names)


def skipped_set_values(system, set_name: str, component: str, names: list[str]) -> str:
    """The warning line for parameter-set values a component's FMU has no variable for."""
    bases = list(dict.fromkeys(n.split("[")[0] for n in names))
    return (f"{component} ({system.components[component].source}): parameter set {set_name}: "
            f"{len(names)} value(s) skipped, no such variables: {', '.join(bases)}")


def skipped_value(system, qualified: str, where: str) -> str:
    comp = qualified.partition(".")[0]
    return (f"{where}: {qualified} skipped: the replacement {system.components[comp].source} "
            "has no such variable")
