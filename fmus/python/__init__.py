"""The Python flavour of the FMUs (pythonfmu over the C cores) and components prototyped in Python."""
