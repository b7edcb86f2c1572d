"""Co-simulation of the CubeSat ADCS FMUs: SSP generation and packaging, the fmpy-based
master, scenarios, KPIs, plots and reports, the `adcs-cosim` command line and its Python API
(`orchestration.api.run_scenario`)."""
