"""Shared test configuration: the tests import their helpers (fmu_harness, clib, fmi_builds) as
top-level modules from this folder."""
