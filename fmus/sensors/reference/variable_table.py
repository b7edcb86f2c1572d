"""Write the variable table of fmus/sensors/README.md from the interface table (between the
`<!-- variables -->` markers): `.venv/bin/python fmus/sensors/reference/variable_table.py`."""
from __future__ import annotations

import sys
from pathlib import Path

from fmus.sensors.interface import SENSORS

README = Path(__file__).resolve().parents[1] / "README.md"
BEGIN, END = "<!-- variables -->", "<!-- /variables -->"


def _start(v) -> str:
    if v.causality == "output":
        return ""
    flat = v.flat_start()
    text = ", ".join(str(x).lower() if v.type == "Boolean" else f"{x:.10g}" if v.type == "Real" else str(x)
                     for x in flat)
    return f"({text})" if v.shape else text


def table() -> str:
    rows = ["| name | start | unit | causality | variability | description |",
            "|---|---|---|---|---|---|"]
    for v in SENSORS.variables:
        name = v.name + ("[" + ",".join(map(str, v.shape)) + "]" if v.shape else "")
        rows.append(f"| `{name}` | {_start(v)} | {v.unit} | {v.causality} | {v.variability} | {v.description} |")
    return "\n".join(rows)


def render(text: str) -> str:
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{table()}\n{END}{tail}"


def main() -> int:
    README.write_text(render(README.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
