"""The variable table of each model's README, written from its interface table between the
`<!-- variables -->` markers: `python -m fmus.readme_tables` (tests/models/test_readme_tables.py
checks that each README is current)."""
from __future__ import annotations

import sys

from .compile import MODELS, Model

BEGIN, END = "<!-- variables -->", "<!-- /variables -->"


def _start(v) -> str:
    if v.causality == "output":
        return ""
    flat = v.flat_start()
    text = ", ".join(str(x).lower() if v.type == "Boolean" else f"{x:.10g}" if v.type == "Real" else str(x)
                     for x in flat)
    return f"({text})" if v.shape else text


def table(model: Model) -> str:
    rows = ["| name | start | unit | causality | variability | description |",
            "|---|---|---|---|---|---|"]
    for v in model.interface.variables:
        name = v.name + ("[" + ",".join(map(str, v.shape)) + "]" if v.shape else "")
        rows.append(f"| `{name}` | {_start(v)} | {v.unit} | {v.causality} | {v.variability} | {v.description} |")
    return "\n".join(rows)


def render(model: Model, text: str) -> str:
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{table(model)}\n{END}{tail}"


def main() -> int:
    for model in MODELS.values():
        readme = model.folder / "README.md"
        if BEGIN in readme.read_text():
            readme.write_text(render(model, readme.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
