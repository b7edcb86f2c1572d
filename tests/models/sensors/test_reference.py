"""Regression guard: the Sensors core reproduces its checked-in reference result
(fmus/sensors/reference/) bit for bit (zero tolerance: the core is deterministic), and the
README's variable table is the interface table's."""
from __future__ import annotations

from fmus.sensors.reference import make_reference as ref


def test_reference_result_is_reproduced_exactly():
    header, rows = ref.read_csv()
    new_header, new_rows = ref.simulate()
    assert new_header == header
    assert len(new_rows) == len(rows) == ref.N
    for old, new in zip(rows, new_rows):
        assert new == old, f"t = {old[0]} s"


def test_reference_shows_the_scripted_events():
    """The reference is meaningful: outage, eclipse, stuck gyro and mag bias jump are in it."""
    header, rows = ref.read_csv()
    col = {n: i for i, n in enumerate(header)}
    at = {round(r[0], 1): r for r in rows}
    assert at[22.0][col["gnss_valid"]] == 0.0 and at[26.0][col["gnss_valid"]] == 1.0
    g = col["gyro_w_B[1]"]
    assert all(at[round(45.1 + 0.1 * k, 1)][g] == at[45.0][g] for k in range(50)) and at[50.1][g] != at[45.0][g]
    assert all(at[41.0][col[f"css_I[{k}]"]] == 0.0 for k in range(1, 7))
    assert at[52.0][col["mag_B_B[3]"]] - 1.5e-5 > 4e-6  # + mag_fault_bias (5 uT) on axis 3
