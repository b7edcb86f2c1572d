"""Co-simulation of the CubeSat ADCS FMUs: the `adcs-cosim` command line (`cli`) and its
Python API (`api.run_scenario`) on top of seven sub-packages, one concern each.

Layers, top to bottom; a module imports only from its own layer or those below it (checked by
tests/system/test_layout.py, see ARCHITECTURE.md):

    cli
    validation   the papers' validation report (docs/validation.md)
    testbench    testing one FMU for a socket (`adcs-cosim test-fmu`, the pytest plugin)
    campaign     Monte Carlo campaigns on Dask and their report
    api          run_scenario, compare_runs: one run, from scenario to report
    scenario     the scenario files and their requirements
    analysis     KPIs, plots, the HTML reports   |   ssp   the system description, the sockets
    engine       stepping the FMUs, recording their outputs
    errors       the error types every layer raises   |   names   the components' names
"""
