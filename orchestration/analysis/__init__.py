"""Analysis of a run: KPIs (`kpi`, with their labels in `kpi_labels`), plots, the run's HTML
report and the comparison of runs, and the text tables the command line prints.
May import: `orchestration.engine` (to read recorded signals), `orchestration.errors`.
"""
