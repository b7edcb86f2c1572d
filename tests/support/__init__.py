"""The tests' helpers (no tests here), imported as `support.<module>` (pyproject's pytest
`pythonpath` puts tests/ on sys.path): the FMU and C drivers, each model's helpers, the child
processes, and the C and data the tests build (native/, fmi_model/, vendor/)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]   # the repository
