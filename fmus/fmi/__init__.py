"""The FMI wrapper in C (instance.c, fmi2.c, fmi3.c): a package only so that its sources install
with fmus."""
