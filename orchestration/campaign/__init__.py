"""Monte Carlo campaigns: dispersions drawn from the scenario's [montecarlo] table, the runs on
Dask with resume and retry (`montecarlo`), and the campaign's report (`report`).
May import: `orchestration.api` and every layer below it.
"""
