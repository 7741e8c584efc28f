"""Raw output to tables: tau-displacement curves and results (analysis), peak and
critical-state strength (strength), the interval of a correlated series (window),
statistics across specimens (statistics), the stop rule's calibration (calibration),
diagnostics and stability of a run (diagnostics, stability) and the contact network
(microstructure)."""
