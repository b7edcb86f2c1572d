"""The errors the command line reports as one line and a non-zero exit."""
from __future__ import annotations


class CosimError(Exception):
    """Base: the message is one clear line for the user."""


class SspError(CosimError):
    """The SSP cannot be used as a system (missing file, bad connection, unknown set)."""


class ScenarioError(CosimError):
    """A scenario, override or value that does not fit the system."""


class FmuCallError(CosimError):
    """An FMU call failed mid-run."""

    def __init__(self, component: str, time: float, function: str, status: int,
                 messages: list[tuple[int, str]]):
        """messages: the instance's recent log as (status, text); the first error-level one
        is the cause (a run stops at the first error, so all of them belong to this call)."""
        self.component, self.time, self.function, self.status = component, time, function, status
        self.messages = [m for s, m in messages if s >= 3 and m.strip()]
        label = {1: "warning", 2: "discard", 3: "error", 4: "fatal"}.get(status, str(status))
        cause = self.messages[0].strip().splitlines()[0] if self.messages else "(no log message)"
        super().__init__(f"{component} failed at t = {time:.6g} s: {function} returned "
                         f"{label}: {cause}")
