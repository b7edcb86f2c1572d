"""The code's layout (ARCHITECTURE.md): the layers call downward only, the import graph has no
cycle, no block of six or more lines is copied anywhere in the product's code, and no Python name
is used that is not defined (code that only long runs reach, such as the validation's campaigns,
would otherwise fail first in `make validate`)."""
from __future__ import annotations

import graphlib
from pathlib import Path

import grimp
import pytest
from importlinter import cli as importlinter
from pylint.checkers.symilar import Symilar
from pylint.lint import Run as pylint_run

ROOT = Path(__file__).resolve().parents[2]
PRODUCT = ("orchestration", "fmus", "benchmarks", "tools")
# not ours to shape: the FMI standard's headers; generated: the IGRF coefficient table
NOT_WRITTEN_HERE = ("fmus/fmi/headers/", "fmus/common/igrf14_table.h")


def test_the_layers_call_downward_only(monkeypatch):
    monkeypatch.chdir(ROOT)
    status = importlinter.lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True)
    assert status == importlinter.EXIT_STATUS_SUCCESS, "lint-imports: a contract in pyproject.toml is broken"


def test_the_import_graph_has_no_cycle():
    graph = grimp.build_graph("orchestration", "fmus")
    imports = {m: graph.find_modules_directly_imported_by(m) for m in graph.modules}
    try:
        list(graphlib.TopologicalSorter(imports).static_order())
    except graphlib.CycleError as err:
        pytest.fail(f"import cycle: {' -> '.join(err.args[1])}")


def _sources(suffixes):
    return sorted(p for d in PRODUCT for p in (ROOT / d).rglob("*")
                  if p.suffix in suffixes and "__pycache__" not in p.parts
                  and not str(p.relative_to(ROOT)).startswith(NOT_WRITTEN_HERE))


@pytest.mark.parametrize("suffixes", [(".py",), (".c", ".h")], ids=["python", "c"])
def test_no_block_of_six_lines_is_copied(suffixes):
    python = suffixes == (".py",)
    # imports and docstrings are Python-only options (they parse the file as Python)
    finder = Symilar(min_lines=6, ignore_comments=True, ignore_docstrings=python, ignore_imports=python,
                     ignore_signatures=False)
    for path in _sources(suffixes):
        with open(path, encoding="utf-8") as stream:
            finder.append_stream(str(path.relative_to(ROOT)), stream)
    # each similarity: (lines, {(file, first, last line index), ...}), the pinned pylint's API
    copies = [f"{n} lines: " + ", ".join(sorted(f"{lines.name}:{start + 1}" for lines, start, _end in places))
              for n, places in finder._compute_sims()]
    assert not copies, "copied blocks:\n" + "\n".join(copies)


def test_every_python_name_used_is_defined():
    sources = [str(p.relative_to(ROOT)) for p in _sources((".py",))]
    run = pylint_run(["--disable=all", "--enable=undefined-variable,used-before-assignment,undefined-all-variable",
                      "--score=n", *sources], exit=False)
    assert run.linter.msg_status == 0, "pylint: a name is used that is not defined (above)"
