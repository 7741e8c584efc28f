"""What a reader sees: figures (plots), the Markdown report (report), frames of the
specimen (visual) and films (movie)."""
