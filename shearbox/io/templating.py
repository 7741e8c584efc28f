"""The one Jinja environment of shearbox's decks (templates/), and its one filter.

Templates hold engine syntax and no arithmetic: every number is computed in Python and
reaches a template as a number, which ``num`` writes so that LAMMPS (or LIGGGHTS) reads
back exactly the same value (``words`` writes a list of them as one line's words). shearbox.run.deck renders whole decks with it, shearbox.physics.laws and
shearbox.engines.liggghts the contact lines of one law."""

from __future__ import annotations

import math

import jinja2

from shearbox.paths import templates_dir


def num(value) -> str:
    """A number as LAMMPS reads it back exactly (the templates' only formatting): an int
    as itself, a float as its repr (``1e8`` is written ``100000000.0``)."""
    if isinstance(value, bool):
        raise TypeError("a boolean is not a number for a deck")
    if isinstance(value, int):
        return str(value)
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value!r} in a deck")
    return repr(value)


def words(values) -> str:
    """A list as words of one deck line (type lists, step lists, column names): numbers
    through :func:`num`, anything else as its text."""
    return " ".join(num(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
                    for v in values)


def environment() -> jinja2.Environment:
    """trim_blocks/lstrip_blocks so that block tags leave no blank lines; StrictUndefined
    so that a missing context value is an error, not an empty word in a deck."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined, autoescape=False,
    )
    env.filters["num"] = num
    env.filters["words"] = words
    return env


def render_lines(template: str, context: dict) -> list[str]:
    """A template that renders a few deck lines (a law's contact lines), as a list of
    lines without blank ones: they travel in a deck's context as a list (shearbox.run.deck)."""
    text = environment().get_template(template).render(**context)
    return [line for line in text.splitlines() if line.strip()]
