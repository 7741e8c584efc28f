"""Studies over several run folders: sweeps of one setting at a time (sweep), pooled run
folders (compare) and the published pages built from them (pages)."""
