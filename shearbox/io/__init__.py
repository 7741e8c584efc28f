"""File formats an engine reads and writes: the raw files' names and columns (rawfiles),
the one dump reader (dumps) and the Jinja rendering of decks (templating)."""
