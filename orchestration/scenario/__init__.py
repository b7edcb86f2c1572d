"""Scenarios: the TOML files in `scenarios/` (`definition`) and the requirements they state,
judged on a run's KPIs (`requirements`).
May import: `orchestration.analysis`, `orchestration.ssp`, `orchestration.engine`, `orchestration.errors`.
"""
