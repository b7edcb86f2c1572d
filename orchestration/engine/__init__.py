"""The engine: it steps the FMUs of a loaded system and records what they say.

Owns the master algorithm (`master`: fixed-step Gauss-Seidel over the SSP's connections, in a C
loop, `loop.c`), the two ways of calling a component (fmpy's FMI 2.0 slaves, or the FMUs' own C
cores in process, `inprocess`), scenario events, the signal recorder and the socket traces, the
value parsing and the child processes that isolate an FMU under test.
May import: `orchestration.errors`, `fmus` (the cores' C API). Nothing else of orchestration.
"""
