"""`python -m mpmlc` runs the command line."""

from mpmlc.entry import run

run()
