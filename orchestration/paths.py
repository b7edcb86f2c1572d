"""The checkout's root, from which the scenarios, the build and the docs are found."""
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
