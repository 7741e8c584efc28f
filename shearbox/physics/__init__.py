"""The physics, with no files and no case: the contact laws and their records (laws), the
size distribution and packed fraction (particles), the box's geometry (geometry), the
dimensionless numbers of a test (regimes), the box's travel in steps (travel) and the
paper's own numbers (paper)."""
