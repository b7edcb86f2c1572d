"""FMU state: fmi2GetFMUstate / SetFMUstate / Serialize / DeSerialize
carry the whole internal state (integrator state, filter covariance, controller
integrators, mode timers, noise generators).

Per FMU, with prescribed time-varying inputs and a 0.1 s step: a run from 0 to 600 s is the
reference. Its state at 300 s, serialised to bytes, is restored into a FRESH instance built
with other parameters (so nothing can come from initialisation) and continued: every output
at every step from 300 to 600 s is bit-identical to the reference. The same state restored
into the original instance (rewind) gives the same bits again.
"""
import pytest

from support.fmi_state import CASES, Stepper
from support.fmu_harness import FmuRunner

N_HALF = 3000  # 300 s


@pytest.fixture(scope="module", params=list(CASES))
def saved(request):
    name = request.param
    inputs, params, _ = CASES[name]
    with FmuRunner(name, params, inputs=inputs(0.0), instance_name="reference") as ref:
        st = Stepper(ref, inputs)
        st.run(N_HALF)
        t_half = ref.time
        state = ref.slave.getFMUstate()
        blob = ref.slave.serializeFMUstate(state)
        second_half = st.run(N_HALF)
        # rewind the same instance to 300 s and run the second half again
        ref.slave.setFMUstate(state)
        ref.time = t_half
        rewound = st.run(N_HALF)
        ref.slave.freeFMUstate(state)
        modes = {r[1][0] for r in second_half} if name == "AdcsFsw" else None
    yield name, t_half, blob, second_half, rewound, modes


def test_rewind_in_the_same_instance_is_bit_identical(saved):
    name, _, _, second_half, rewound, _ = saved
    assert rewound == second_half


def test_serialised_state_into_a_fresh_instance_is_bit_identical(saved):
    name, t_half, blob, second_half, _, modes = saved
    inputs, _, fresh_params = CASES[name]
    assert isinstance(blob, bytes) and len(blob) > 1000
    with FmuRunner(name, fresh_params, inputs=inputs(0.0), instance_name="fresh") as fresh:
        st = Stepper(fresh, inputs)
        before = st.outputs()
        state = fresh.slave.deSerializeFMUstate(blob)
        fresh.slave.setFMUstate(state)
        fresh.slave.freeFMUstate(state)
        fresh.time = t_half
        continued = st.run(N_HALF)
    assert before != second_half[0]     # the fresh instance really started elsewhere
    assert continued == second_half
    if modes is not None:               # the FSW case exercised its mode logic and filter
        assert 2 in modes
