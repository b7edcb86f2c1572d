"""Comparing runs (orchestration/analysis/compare.py, `adcs-cosim compare`) on run folders written by
hand: common signals, the differences (exact, and onto the baseline's grid where the grids
differ), the requirement tables side by side, and the errors."""
from __future__ import annotations

import json

import numpy as np
import pytest

from orchestration.api import compare_runs
from orchestration.cli import main
from orchestration.errors import CosimError
from orchestration.engine.recorder import CsvRecorder


def write_run(folder, t, columns: dict, requirements=(), units=None):
    """A run folder as `adcs-cosim run` leaves it: signals.csv and summary.json."""
    folder.mkdir(parents=True)
    rec = CsvRecorder(folder / "signals.csv", list(columns))
    rec.write(t, np.column_stack(list(columns.values())))
    rec.close()
    units = units or {}
    summary = {"scenario": "hand-made", "complete": True, "kpis": {"pointing": {"max_deg": float(columns["a"][-1])}},
               "requirements": list(requirements), "verdict": {"met": sum(r["passed"] for r in requirements),
                                                                "failed": sum(not r["passed"] for r in requirements),
                                                                "all_met": all(r["passed"] for r in requirements)},
               "columns": [{"name": "time", "type": "Real", "unit": "s"},
                           *({"name": c, "type": "Real", "unit": units.get(c, "")} for c in columns)]}
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def row(rid, value, passed):
    return {"id": rid, "text": f"requirement {rid}", "kpi": "pointing.max_deg", "element": None, "max": 2.0,
            "min": None, "unit": "deg", "value": value, "margin": 2.0 - value, "passed": passed, "paper": ""}


@pytest.fixture
def runs(tmp_path):
    t = np.arange(0.0, 11.0)
    base = write_run(tmp_path / "base", t, {"a": t * 0.1, "w[1]": np.sin(t), "w[2]": np.cos(t), "only_base": t},
                     [row("p", 1.0, True)], {"w[1]": "rad/s", "w[2]": "rad/s"})
    other = write_run(tmp_path / "other", t, {"a": t * 0.1 + 0.25, "w[1]": np.sin(t), "w[2]": np.cos(t) * 2.0},
                      [row("p", 2.5, False)], {"w[1]": "rad/s", "w[2]": "rad/s"})
    return base, other


def test_common_signals_and_their_largest_differences(runs, tmp_path):
    base, other = runs
    result = compare_runs([base, other], out_dir=tmp_path / "cmp")
    assert result.common == ["a", "w[1]", "w[2]"]                     # only_base is not in both
    assert result.largest["a"] == [pytest.approx(0.25, abs=1e-15)]
    t = np.arange(0.0, 11.0)
    assert result.largest["w"] == [pytest.approx(np.max(np.abs(np.cos(t))), rel=1e-15)]
    page = result.page.read_text()
    assert result.page == tmp_path / "cmp" / "compare.html" and (tmp_path / "cmp" / "plotly.min.js").exists()
    # one overlay and one difference panel per signal, the vector's components together
    assert page.count("data-panel='sig") == 2 and page.count("data-panel='dif") == 2
    assert "requirement p" in page and page.count("PASS") == 1 and page.count("FAIL") == 1


def test_an_identical_signal_is_reported_identical_and_stored_once(runs, tmp_path):
    base, _ = runs
    same = write_run(tmp_path / "same", np.arange(0.0, 11.0), {"a": np.arange(0.0, 11.0) * 0.1,
                                                               "w[1]": np.zeros(11), "w[2]": np.zeros(11)})
    result = compare_runs([base, same], out_dir=tmp_path / "cmp2")
    assert result.largest["a"] == [0.0]
    data = json.loads(result.page.read_text().split("id='report-data'>")[1].split("</script>")[0])
    panel = next(p for p in data["timeplots"]["panels"] if p["id"] == "sig0")
    assert panel["traces"][0]["y"] == panel["traces"][1]["y"]          # the same stored array


def test_another_grid_is_interpolated_onto_the_baselines_times(runs, tmp_path):
    base, _ = runs
    t2 = np.arange(0.0, 8.01, 0.5)                                       # finer, and ends before the baseline
    fine = write_run(tmp_path / "fine", t2, {"a": t2 * 0.1 + 1.0, "w[1]": t2, "w[2]": t2})
    result = compare_runs([base, fine], out_dir=tmp_path / "cmp3")
    from orchestration.analysis.compare import load_run, on_baseline
    y = on_baseline(load_run(base), load_run(fine), "a")
    assert np.allclose(y[:9], np.arange(0.0, 9.0) * 0.1 + 1.0, rtol=0, atol=1e-12)
    assert np.isnan(y[9:]).all()                                         # past the other run's end
    assert result.largest["a"] == [pytest.approx(1.0, abs=1e-12)]


def test_the_command_line_mirrors_the_api(runs, tmp_path, capsys):
    base, other = runs
    assert main(["compare", str(base), str(other), "--out", str(tmp_path / "c")]) == 0
    assert "compared 2 runs, 3 common signals" in capsys.readouterr().out
    assert (tmp_path / "c" / "compare.html").exists()


def test_errors_name_the_folder(runs, tmp_path):
    base, _ = runs
    with pytest.raises(CosimError, match="at least two"):
        compare_runs([base])
    (tmp_path / "empty").mkdir()
    with pytest.raises(CosimError, match="empty is not a run folder"):
        compare_runs([base, tmp_path / "empty"])
