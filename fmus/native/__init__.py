"""The native linux64 binary of our FMUs: a C loader in front of pythonfmu's binary."""
