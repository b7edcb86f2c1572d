"""Every model's README carries the variable table its interface table gives (fmus/readme_tables.py)."""
import pytest

from fmus.compile import MODELS
from fmus.readme_tables import render


def test_every_model_is_covered():
    assert sorted(m.folder.name for m in MODELS.values()) == ["adcs_fsw", "plant", "sensors"]


@pytest.mark.parametrize("model", MODELS.values(), ids=lambda m: m.identifier)
def test_the_readme_variable_table_is_current(model):
    text = (model.folder / "README.md").read_text()
    assert render(model, text) == text, "run `python -m fmus.readme_tables`"


def test_a_readme_without_the_markers_is_refused():
    model = next(iter(MODELS.values()))
    with pytest.raises(ValueError, match="no <!-- variables --> ... <!-- /variables --> section"):
        render(model, "# A model\n\n| name | unit |\n|---|---|\n| `x` | m |\n")
