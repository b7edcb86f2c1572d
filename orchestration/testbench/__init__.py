"""Testing one FMU, ours or a vendor's, for a socket: `adcs-cosim test-fmu` (`runner`) at its
three levels (contract, open loop against a reference trace, closed-loop acceptance), FMI
behaviour cases, signal checks, and the pytest plugin with its assertions (`fmu_asserts`).
May import: `orchestration.campaign`, `orchestration.api` and every layer below them.
"""
