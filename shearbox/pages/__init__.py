"""The published pages' figures and tables (docs/results/), from run folders or the
committed tables: library code, so that the tests import what a page shows and the bench
scripts only call it."""
