"""The DEM engines shearbox runs its decks on, by name: ``get(name)`` gives the
:class:`~shearbox.engines.base.Engine` of a case file's ``[engine] name``, ``names()`` every
name a case file or ``--engine`` may give.

Adding an engine (docs/CONTRACTS.md, "Engines"): a module here with one Engine instance,
listed in :data:`_ENGINES`; its templates/<template_dir>/ folder; and an entry in the
``engines`` of each law it runs (shearbox.physics.laws), with the case schema's list of names
(shearbox.model.case.EngineTable) made to match.
"""

from __future__ import annotations

from shearbox.engines.base import Engine, Refusal
from shearbox.engines.lammps import LAMMPS
from shearbox.engines.liggghts import LIGGGHTS

__all__ = ["Engine", "Refusal", "UnknownEngineError", "default", "get", "names"]

#: every engine, the default first
_ENGINES: dict[str, Engine] = {engine.name: engine for engine in (LAMMPS, LIGGGHTS)}


class UnknownEngineError(ValueError):
    """A name no engine has (a case file's names are checked by its schema first)."""


def names() -> tuple[str, ...]:
    """The engines' names, the default first."""
    return tuple(_ENGINES)


def get(name: str) -> Engine:
    """The engine of that name (UnknownEngineError naming the known ones otherwise)."""
    try:
        return _ENGINES[name]
    except (KeyError, TypeError):
        raise UnknownEngineError(f"unknown engine {name!r}; expected one of {names()}") from None


def default() -> Engine:
    """The engine of a case without an ``[engine]`` table: lmp_shearbox, which runs every
    law."""
    return LAMMPS
