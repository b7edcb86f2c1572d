"""The values a model core (fmus.core.Core) is started with when a test builds it directly,
without FMI and without the SSP: its interface's start values, which are CONASAT's by design
(tests/orchestration/ssp/test_files.py checks them against the SSP's parameter set), with the
test's own values on top."""
from __future__ import annotations


def core_values(interface, kind: str, overrides=()) -> dict:
    """A model core's values of `kind` ("parameter", "input"): the interface's start values,
    then `overrides`."""
    values = {v.name: v.start for v in interface.of(kind)}
    values.update(overrides)
    return values
