"""The papers' validation: every number Carrara et al. (CONASAT) and Dumitriu and Secară (Goliat)
give, reproduced and judged (`paper`), written to docs/validation.md from Markdown templates
(`templates/`); the eclipse-geometry fit (`eclipse_fit`). Run with `python -m orchestration.validation`.
May import: every layer below the command line.
"""
