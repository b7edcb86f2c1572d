"""Each model's README carries the variable table its interface table gives (fmus/readme_tables.py)."""
import pytest

from fmus.compile import MODELS
from fmus.readme_tables import BEGIN, render


@pytest.mark.parametrize("model", [m for m in MODELS.values() if BEGIN in (m.folder / "README.md").read_text()],
                         ids=lambda m: m.identifier)
def test_the_readme_variable_table_is_current(model):
    text = (model.folder / "README.md").read_text()
    assert render(model, text) == text, "run `python -m fmus.readme_tables`"
