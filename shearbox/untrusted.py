"""Text from outside (paths, names) that may end up in a LAMMPS deck or a path.

LAMMPS reads a deck line by line: a line break inside a value written into a deck (a
comment included) starts a command of its own. Tried: a case file named
``a<newline>shell touch x<newline>#.toml`` put ``shell touch x`` on a line of its own in
every deck written from it. So every string that reaches a deck is checked by
:func:`control_characters` (shearbox.run.deck.render checks the whole template context) and
refused when it holds any control character (Unicode category Cc: line feed, carriage
return, tab, form feed, NUL, ...; and the line and paragraph separators U+2028, U+2029).
"""

from __future__ import annotations

import unicodedata

_REFUSED_CATEGORIES = ("Cc", "Zl", "Zp")

_NAMES = {"\n": "a line feed", "\r": "a carriage return", "\t": "a tab", "\x00": "a NUL",
          "\x0b": "a vertical tab", "\x0c": "a form feed", "\x85": "a next-line character",
          "\u2028": "a line separator", "\u2029": "a paragraph separator"}


def control_characters(text: str) -> list[str]:
    """The control characters in ``text``, each as 'a line feed (U+000A)'; empty if none."""
    found = []
    for ch in dict.fromkeys(text):   # each character once, in order of appearance
        if unicodedata.category(ch) in _REFUSED_CATEGORIES:
            name = _NAMES.get(ch, "a control character")
            found.append(f"{name} (U+{ord(ch):04X})")
    return found


def shown(text: str) -> str:
    """``text`` as it can be printed on one line: itself if it is clean, else its repr
    (every control character escaped)."""
    return repr(text) if control_characters(text) else text
