"""LAMMPS with shearbox's pair styles (``lmp_shearbox``, built from custom_pair/ by
``make setup``): the default engine, which runs every law.

Its decks are the templates at the top of templates/, rendered from the context
shearbox.run.deck computes as it is; a finished run's log ends with "Total wall time".
"""

from __future__ import annotations

import os
from pathlib import Path

from shearbox import paths
from shearbox.physics import laws
from shearbox.engines.base import Engine, Refusal, damping_ratios
from shearbox.errors import MissingFileError


class Lammps(Engine):
    name = "lammps"
    title = "LAMMPS"
    executable_name = "lmp_shearbox"
    env_var = "SHEARBOX_LMP"
    fix = f"set ${env_var} to the {executable_name} binary, or unset it and run `make setup`"
    template_dir = ""
    end_marker = "Total wall time"
    #: the slowest law's rate measured at full size (the spring law's 5.0 M atom-steps/s;
    #: distance 9.2, hertz_mindlin 5.4 M/s; docs/performance.md)
    atom_steps_per_core_s = 5.0e6

    def executable(self) -> Path:
        """$SHEARBOX_LMP, else lmp_shearbox on PATH, else the repository's build folder."""
        found = paths.find_executable(self.env_var, self.executable_name)
        if found is not None:
            return found
        built = paths.REPO_DIR / "build" / "custom_pair" / self.executable_name
        if built.exists():
            return built
        raise MissingFileError(f"{self.executable_name} not found: run `make setup` (or set "
                               f"${self.env_var} to the binary)")

    def manifest_name(self) -> str:
        """$SHEARBOX_LMP as it was given, else the binary's name."""
        return os.environ.get(self.env_var) or self.executable_name

    def refusal(self, model) -> Refusal | None:
        """pair granular's ``damping tsuji`` (the laws other than gran/distance's) gives no
        damping ratio between 0 and TSUJI_ALPHA_MIN / 2 (shearbox.physics.laws.granular_damping):
        such a ratio is refused when the case is read, not later by the deck writer."""
        for field, name, h in damping_ratios(model):
            if not laws.law(name).gran_distance and 0 < 2 * h < laws.TSUJI_ALPHA_MIN:
                return Refusal(field, h, f"law {name!r} runs on pair granular, whose damping "
                                         f"tsuji gives no ratio between 0 and "
                                         f"{laws.TSUJI_ALPHA_MIN / 2:.3g}: use 0 or a larger one")
        hs = getattr(model.shear, "tangential_damping_ratio", None)
        if hs and model.shear.damping_ratio == 0.0:
            for name in model.study.laws:
                if not laws.law(name).gran_distance:
                    return Refusal("shear.tangential_damping_ratio", hs,
                                   f"law {name!r} runs on pair granular, whose tangential "
                                   "dashpot is a multiple of the normal one: with "
                                   "shear.damping_ratio = 0 it can only be 0")
        return None


LAMMPS = Lammps()
