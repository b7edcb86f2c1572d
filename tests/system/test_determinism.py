"""Determinism across processes, whole system: the same scenario and seed run by the command
line in two separate processes (started together, with different PYTHONHASHSEED, so nothing
may depend on set or dict hashing order or on which process runs first) write byte-identical
signals.csv files and the same KPIs; a third process with another sensor seed writes a
different file, so the comparison can fail.

The run: conasat-nominal for 300 s (3000 steps) with the star tracker on, 300 rows of more than
50 signals (truth, every measurement, the MEKF's estimates and covariances, the commands), so
every noise stream, the filter and the wheel PID are in the compared bytes.
"""
from __future__ import annotations

from support.reliability_system import SSP, needs_ssp, read_rows, start_cli, summary

pytestmark = needs_ssp


def test_two_processes_write_identical_bytes(tmp_path):
    runs = {"a": ({"PYTHONHASHSEED": "1"}, []), "b": ({"PYTHONHASHSEED": "4242"}, []),
            "seed 2": ({"PYTHONHASHSEED": "1"}, ["--set", "sensors.seed=2"])}
    procs = {k: start_cli("run", "conasat-nominal", "--stop", "300", "--ssp", SSP, "--out", tmp_path / k,
                          "--set", "sensors.st_on=true", "--quiet", "--no-plots", *args, env=env)
             for k, (env, args) in runs.items()}
    for k, p in procs.items():
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, (k, err)
    data = {k: (tmp_path / k / "signals.csv").read_bytes() for k in runs}
    header, rows = read_rows(tmp_path / "a" / "signals.csv")
    assert len(rows) == 300 and len(header) > 50
    assert data["a"] == data["b"]
    assert data["a"] != data["seed 2"]
    assert summary(tmp_path / "a")["kpis"] == summary(tmp_path / "b")["kpis"]
    # the seed changes the measurements, hence the estimates, not the initial truth
    _, rows2 = read_rows(tmp_path / "seed 2" / "signals.csv")
    col = {name: k for k, name in enumerate(header)}
    assert rows2[0][col["plant.q_BI[1]"]] == rows[0][col["plant.q_BI[1]"]]
    assert any(r[col["adcs_fsw.q_BI_est[1]"]] != r2[col["adcs_fsw.q_BI_est[1]"]] for r, r2 in zip(rows, rows2))
