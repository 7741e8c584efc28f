"""The case: its schema and loading, checked against the physics and the engine it names
(case), and what a study will cost before it runs (cost)."""
