"""The recorder's CSV round trip: doubles back bit for bit (non-finite ones too), typed columns,
no rows, the rows it keeps equal to the file's; its size estimate against a real run's file."""
from __future__ import annotations

import numpy as np

from orchestration.engine.recorder import CsvRecorder, estimate_bytes, read_signals


def _write(path, rows, columns, types=None, block=5):
    """rows [(t, values)], written in blocks of `block` rows; the path and the rows kept."""
    rec = CsvRecorder(path, columns, types, flush_rows=7)
    for k in range(0, len(rows), block):
        rec.write([t for t, _ in rows[k:k + block]], [v for _, v in rows[k:k + block]])
    return rec.close(), rec.signals


def test_doubles_come_back_bit_for_bit(tmp_path):
    rng = np.random.default_rng(5)
    # awkward doubles: subnormals, huge, tiny, many digits, negative zero
    x = np.concatenate([rng.standard_normal(500) * 10.0 ** rng.integers(-300, 300, 500),
                        [5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, -0.0, 0.1, 1 / 3]])
    rows = [(0.1 * k, [v, k % 3 - 1, k % 2]) for k, v in enumerate(x)]
    path, kept = _write(tmp_path / "signals.csv", rows, ["x", "mode", "flag"], ["Real", "Integer", "Boolean"])
    got = read_signals(path, {"mode": "Integer", "flag": "Boolean"})
    assert got.dtype.names == ("time", "x", "mode", "flag")
    assert got.tobytes() == kept.tobytes() and got.dtype == kept.dtype
    first, second = (line.split(",") for line in path.read_text().splitlines()[1:3])
    assert first[2:] == ["-1", "0"] and second[2:] == ["0", "1"]          # integers as integers
    assert len(first[1]) <= len(repr(float(x[0]))) and len(second[1]) <= len(repr(float(x[1])))  # shortest
    assert got["x"].tobytes() == x.tobytes()
    assert got["time"].tobytes() == np.array([0.1 * k for k in range(len(x))]).tobytes()
    assert got["mode"].dtype == np.int32 and list(got["mode"][:4]) == [-1, 0, 1, -1]
    assert got["flag"].dtype == np.bool_ and list(got["flag"][:3]) == [False, True, False]


def test_non_finite_values_keep_their_sign(tmp_path):
    rows = [(0.0, [1.5, 2]), (0.5, [float("nan"), 3]), (1.0, [float("-inf"), 4]), (1.5, [float("inf"), 5])]
    path, kept = _write(tmp_path / "signals.csv", rows, ["x", "mode"], ["Real", "Integer"], block=2)
    got = read_signals(path, {"mode": "Integer"})
    assert got.tobytes() == kept.tobytes()
    assert np.isnan(got["x"][1]) and list(got["x"][2:]) == [-np.inf, np.inf] and list(got["mode"]) == [2, 3, 4, 5]


def test_a_single_row_and_no_rows(tmp_path):
    path, kept = _write(tmp_path / "one.csv", [(2.5, [1.25])], ["x"])
    one = read_signals(path)
    assert one.shape == (1,) and one["time"][0] == 2.5 and one["x"][0] == 1.25 and kept.tobytes() == one.tobytes()
    path, kept = _write(tmp_path / "none.csv", [], ["x", "y"])
    none = read_signals(path)
    assert none.shape == (0,) and none.dtype.names == ("time", "x", "y") and kept.shape == (0,)


def test_the_size_estimate_is_within_15_percent_of_real_runs(tmp_path):
    """The bytes-per-value figures against signals.csv of a CONASAT and a Goliat run (in-process,
    a few seconds): the disk check before a run (preflight.check_disk) uses this estimate."""
    import json

    from orchestration.api import run_scenario
    for name, stop in (("conasat-nominal", 3000.0), ("goliat-case1", 100.0)):
        r = run_scenario(name, stop_time=stop, out_dir=tmp_path / name, plots=False, engine="inprocess")
        types = [c["type"] for c in json.loads((r.out_dir / "summary.json").read_text())["columns"]]
        real = (r.out_dir / "signals.csv").stat().st_size
        assert abs(estimate_bytes(types, len(r.signals)) / real - 1.0) < 0.15, (name, real)
