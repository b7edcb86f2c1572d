"""The system description: the SSP 1.0 package and the components' sockets.

Owns generating `build/ssp/CubeSatADCS.ssp` from the FMUs' interface tables (`generate`,
`package`, `readme`, `parameter_sets`), reading one back into a `System` (`ssd`, `system`,
`preflight`), a socket's contract (`contract`) and swapping a component for a vendor's FMU (`swap`).
May import: `orchestration.engine`, `orchestration.errors`, `fmus` (the interface tables).
"""
