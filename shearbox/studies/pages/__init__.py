"""The published pages' figures and tables (docs/results/, docs/distance_law.md), from run
folders, the committed tables or tiny engine runs: library code, so that the tests import
what a page shows and the bench scripts only call it."""
