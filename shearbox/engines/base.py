"""The interface of a DEM engine: what the rest of shearbox may ask of one.

An engine is one module of this package holding one instance of an :class:`Engine`
subclass, listed in the registry (shearbox/engines/__init__.py). Every other module asks
the case's engine (``Case.engine``, or ``engines.get(name)``) instead of asking which
engine it is: no engine name is compared outside this package (checked by
tests/packaging/test_engine_names.py). What an engine answers:

* its name (the case file's ``[engine] name`` and ``--engine``), the title messages call
  it by, its binary and the environment variable that names one;
* :meth:`Engine.executable` and :meth:`Engine.checked_executable`: where the binary is,
  and the same checked to be a program, a missing or wrong one refused in one line that
  names this engine, its binary and its variable;
* :attr:`Engine.end_marker`: the line its finished log holds (shearbox.run.runner);
* :meth:`Engine.refusal`: what in a case it cannot run (a law, a feature, a damping
  ratio), as the field, the value and the reason, or None; shearbox.model.case raises it as a
  CaseError when the case is read;
* :meth:`Engine.template` and :meth:`Engine.adapt_context`: how a stage's deck is
  rendered, the folder of its templates under templates/ and what it changes in the
  context shearbox.run.deck computed;
* :attr:`Engine.atom_steps_per_core_s`: the rate the cost estimate assumes
  (shearbox.model.cost);
* :attr:`Engine.not_measured`: what its run folders' reports cannot measure
  (shearbox.output.report), or None.

The engines sit below the case in the package's layers (pyproject.toml): the case
consults their refusals when it is read, so an engine never imports shearbox.model.case; the
``case`` an engine receives is a shearbox.model.case.Case.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, Callable, NamedTuple

from shearbox import paths
from shearbox.physics.laws import ContactSpec


class Refusal(NamedTuple):
    """What an engine cannot run in a case: the case file's field (``"study.laws"``), the
    value found there and why, in one line."""

    field: str
    value: Any
    reason: str


class Engine(ABC):
    """One DEM engine. A subclass sets the attributes below and implements the abstract
    methods; the others have the meaning said in each."""

    #: the case file's ``[engine] name`` and the command line's ``--engine``
    name: str
    #: how messages call it ("LIGGGHTS")
    title: str
    #: the binary's name on PATH
    executable_name: str
    #: the environment variable that names the binary (it wins over PATH)
    env_var: str
    #: what to do when the binary cannot be found or run (ends every such message)
    fix: str
    #: the folder of its decks under templates/ ("" for templates/ itself)
    template_dir: str
    #: the line the log of a finished run holds; a log without it stopped early
    end_marker: str
    #: atom-steps per second of one core that the cost estimate assumes (shearbox.model.cost)
    atom_steps_per_core_s: float
    #: what a report of its run folders says it does not measure, or None
    not_measured: str | None = None

    def described(self) -> str:
        """The engine as messages name it: its title and its binary."""
        return f"{self.title} engine ({self.executable_name})"

    @abstractmethod
    def executable(self) -> Path:
        """The binary: ``$<env_var>`` if set, else found where the engine is installed;
        MissingFileError (one line naming the engine and :attr:`fix`) when there is none.
        Not checked to be a program (:meth:`checked_executable` is)."""

    def checked_executable(self) -> Path:
        """:meth:`executable`, checked to be a program this process may run
        (paths.check_executable): a missing file, a folder or a file that is no program
        is one line naming this engine, the path and :attr:`fix`."""
        return paths.check_executable(self.executable(), self.described(), self.fix)

    def manifest_name(self) -> str:
        """The engine as a test's manifest.json records it."""
        return self.name

    @abstractmethod
    def refusal(self, model: Any) -> Refusal | None:
        """What in a case's model (shearbox.model.case.CaseModel) this engine cannot run, or
        None: the laws, features and damping ratios it has no way to build."""

    def template(self, name: str) -> str:
        """The template of a stage's deck (``"pack.lmp.j2"``) as this engine has it, a path
        under templates/."""
        return f"{self.template_dir}/{name}" if self.template_dir else name

    def adapt_context(self, case: Any, context: dict, contact_spec: Callable[[], ContactSpec],
                      stage: str) -> dict:
        """The context of a stage's deck (shearbox.run.deck: ``stage`` is "pack", "compact" or
        "shear") made this engine's; ``contact_spec`` gives the stage's ContactSpec, for an
        engine that writes its own contact lines. By default the context is taken as
        shearbox.run.deck computed it: the templates/ decks are written for it."""
        return context


def damping_ratios(model: Any):
    """(field, law, damping ratio) of every law of a case's model with the damping ratio it
    is given: the packing law with packing.damping_ratio, each of study.laws with
    shear.damping_ratio (the refusals of the ratios an engine cannot build)."""
    for field, names, h in (("packing.damping_ratio", [model.packing.law], model.packing.damping_ratio),
                            ("shear.damping_ratio", model.study.laws, model.shear.damping_ratio)):
        for name in names:
            yield field, name, h
