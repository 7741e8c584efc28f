"""LIGGGHTS (Debian's ``liggghts``, LIGGGHTS-PUBLIC 3.8) as a second engine for the laws
it has built in (docs/engines.md).

A case picks it with ``[engine] name = "liggghts"``. Everything engine-specific lives here:

* the executable (``liggghts`` on PATH, or ``$SHEARBOX_LIGGGHTS``);
* the one-line refusal of the laws it does not run (:func:`law_refusal`; which laws it
  runs is each law's record, ``engines``, in shearbox.physics.laws), and of what else in a case
  it cannot build (:meth:`Liggghts.refusal`);
* the numbers of its contact lines (``pair_style gran`` + ``fix property/global`` tables,
  :func:`contact_context`), written by templates/liggghts/laws/<law>.lmp.j2, and the
  template folder ``templates/liggghts/`` (LIGGGHTS syntax, no arithmetic);
* the log markers the runner needs: LIGGGHTS prints no "Total wall time" and has no
  ``fix halt``, so its decks print :data:`END_MARKER` as their last command and
  ``shearbox: criterion <id> met on step <N>`` where a stage criterion stopped the run
  (runner._HALT_PRINTED).

Laws on LIGGGHTS
----------------
``spring``
    LIGGGHTS's linear spring-dashpot with tangential history and Coulomb cap:
    ``model hooke/stiffness tangential history`` with k_n, k_t = k_s, and per-unit-mass
    dashpots γ = 2 h sqrt(k / m_ref) for every type pair, m_ref the reduced mass of a d50
    grain with a grain (m50/2), a box-wall disc or a plate disc. A contact of two d50
    grains has the damping ratio h exactly; other pairs h sqrt(m_eff / m_ref) (LAMMPS's
    custom ``spring``, gran/distance, gives every pair h exactly). LIGGGHTS drops the
    tangential dashpot while sliding and rescales only the elastic part at the cap.
``hertz_mindlin``
    ``model hertz tangential history`` with the E and ν of the LAMMPS law
    (shearbox.physics.laws.hertz_material; ``hard_particles yes``) and the restitution
    coefficient the LAMMPS law gives ``damping tsuji`` (the e with α(e) = 2h), so the
    normal law and the restitution are the same. It differs from LAMMPS in the tangential
    stiffness: LIGGGHTS takes Mindlin's 8 G* a from E and ν (k_t/k_n about 0.86 at
    ν = 0.25), LAMMPS the explicit k_t matched to k_s (0.25 of k_n at the working force).
    Its damping needs e > 0: h above 0.6364 (tsuji's reach) is refused.

Refused (custom style gran/distance only, or LAMMPS's own pair granular): ``distance``,
``spring_literal``, ``spring_builtin``, the normal reading "power15", cohesion, and the
visual frames (they need LAMMPS's ``compute pair/local ... cutoff radius``).
"""

from __future__ import annotations

import math
from pathlib import Path

from shearbox import paths, units
from shearbox.io import rawfiles
from shearbox.physics import geometry, laws
from shearbox.engines.base import Engine, Refusal, damping_ratios
from shearbox.errors import MissingFileError
from shearbox.physics.laws import ContactSpec, hertz_material, tsuji_alpha, tsuji_input_for_alpha
from shearbox.io.templating import render_lines

NAME = "liggghts"
TEMPLATE_DIR = "liggghts"          # templates/liggghts/*.lmp.j2
END_MARKER = "shearbox: end of input"
N_TYPES = 4
#: I of a disc (1/2 m r^2) over the I LIGGGHTS's compute erotate/sphere uses (2/5 m r^2)
EROTATE_FACTOR = 0.5 / 0.4


def laws_text() -> str:
    """The laws LIGGGHTS runs, each with what it is there (their records' ``engines``)."""
    return "; ".join(f"{name} ({laws.law(name).engines[NAME]})" for name in laws.laws_on(NAME))


def law_refusal(law: str) -> str | None:
    """Why the law cannot run on LIGGGHTS (one line), or None when it can."""
    rec = laws.law(law)
    if rec.runs_on(NAME):
        return None
    where = ("the custom style gran/distance" if rec.gran_distance
             else f"LAMMPS pair {rec.style}")
    return (f"law {law!r} is not available on engine 'liggghts' (it exists only in "
            f"{where}); LIGGGHTS runs {laws_text()}")


def _pair_table(values: dict[tuple[int, int], float]) -> list[float]:
    """A peratomtypepair table, row by row, of the symmetric values given by (i, j)."""
    return [float(values[(min(i, j), max(i, j))])
            for i in range(1, N_TYPES + 1) for j in range(1, N_TYPES + 1)]


def reference_masses(grain_kg: float, type_masses: dict[int, float]) -> dict[tuple[int, int], float]:
    """m_ref of every type pair: the reduced mass of a d50 grain (``grain_kg``) and a disc
    of the other type; wall-wall pairs (excluded from the neighbour lists) get the
    grain-wall value."""
    def reduced(a: float, b: float) -> float:
        return a * b / (a + b)

    out = {}
    for i in range(1, N_TYPES + 1):
        for j in range(i, N_TYPES + 1):
            other = type_masses[j] if i == geometry.GRAIN else type_masses[i]
            out[(i, j)] = reduced(grain_kg, grain_kg if (i, j) == (1, 1) else other)
    return out


def restitution(h: float) -> float:
    """The restitution LAMMPS's hertz_mindlin gives ``damping tsuji`` for damping ratio h."""
    if not 0 < 2 * h <= tsuji_alpha(0.0):
        raise ValueError(f"hertz_mindlin on LIGGGHTS needs 0 < damping ratio <= "
                         f"{tsuji_alpha(0.0) / 2:.4f} (a restitution coefficient above 0), "
                         f"got {h!r}")
    return tsuji_input_for_alpha(2 * h)


def contact_context(spec: ContactSpec, grain_kg: float,
                    type_masses: dict[int, float]) -> dict:
    """The numbers of the law's LIGGGHTS template (templates/liggghts/laws/<law>.lmp.j2):
    its property/global tables, computed here."""
    if (why := law_refusal(spec.law)) is not None:
        raise ValueError(why)
    if spec.normal_reading != "linear" or spec.cohesion_n != 0.0:
        raise ValueError("LIGGGHTS runs the linear normal reading without cohesion only")
    pairs = reference_masses(grain_kg, type_masses)
    friction = _pair_table({k: spec.mu for k in pairs})
    ctx: dict = {"n_types": N_TYPES}
    if spec.record.takes("hertz_working_force_n"):
        hm = hertz_material(spec)
        e = restitution(spec.damping_ratio_normal)
        ctx.update({"young": [float(hm["E"])] * N_TYPES, "poisson": [float(hm["nu"])] * N_TYPES,
                    "restitution": _pair_table({k: e for k in pairs}), "friction": friction})
        return ctx
    hn, hs = spec.damping_ratio_normal, spec.damping_ratio_tangential
    kn, ks = spec.kn_n_per_m, spec.ks_n_per_m
    ctx["tables"] = [
        ("kn", _pair_table({k: kn for k in pairs})), ("kt", _pair_table({k: ks for k in pairs})),
        ("gamman", _pair_table({k: 2 * hn * math.sqrt(kn / m) for k, m in pairs.items()})),
        ("gammat", _pair_table({k: 2 * hs * math.sqrt(ks / m) for k, m in pairs.items()})),
        ("coefficientFriction", friction),
    ]
    return ctx


def contact_lines(spec: ContactSpec, grain_kg: float, type_masses: dict[int, float]) -> list[str]:
    """The LIGGGHTS lines of the law: communicate, property/global tables, pair_style."""
    return render_lines(f"{TEMPLATE_DIR}/laws/{spec.law}.lmp.j2",
                        contact_context(spec, grain_kg, type_masses))


def damping_refusal(law: str, h: float) -> str | None:
    """Why damping ratio ``h`` cannot be given to the law on LIGGGHTS (one line), or None:
    the Hertz law's damping there is a restitution coefficient, which must be above 0."""
    if not laws.law(law).runs_on(NAME) or not laws.law(law).takes("hertz_working_force_n"):
        return None
    try:
        restitution(h)
    except ValueError as error:
        return str(error)
    return None


class Liggghts(Engine):
    name = NAME
    title = "LIGGGHTS"
    executable_name = "liggghts"
    env_var = "SHEARBOX_LIGGGHTS"
    fix = (f"install the Debian package liggghts (`make setup`), or set ${env_var} to the "
           f"{executable_name} binary")
    template_dir = TEMPLATE_DIR
    end_marker = END_MARKER
    #: half of LAMMPS's rate: LIGGGHTS runs the spring law at about half of LAMMPS's speed
    #: (docs/engines.md)
    atom_steps_per_core_s = 2.5e6
    not_measured = ("Engine: LIGGGHTS. Its sliding share is counted from contact-force dumps "
                    "at the end of the compaction and at every segment end of the shear (not "
                    "at every record), its shear records no stability windows (chatter and "
                    "overlap are not measured; lost atoms, energy growth and creep under load "
                    "are), and it writes no visual frames (docs/engines.md).")

    def executable(self) -> Path:
        """$SHEARBOX_LIGGGHTS, else ``liggghts`` on PATH."""
        found = paths.find_executable(self.env_var, self.executable_name)
        if found is not None:
            return found
        raise MissingFileError(f"{self.described()} not found on PATH ({self.fix})")

    def refusal(self, model) -> Refusal | None:
        """LIGGGHTS runs only the laws it has built in, the linear normal reading without
        cohesion, rough side walls and no visual frames; its Hertz damping is a
        restitution coefficient, which must be above 0."""
        for field, names in (("study.laws", model.study.laws), ("packing.law", [model.packing.law])):
            for law in names:
                if (why := law_refusal(law)) is not None:
                    return Refusal(field, law, why)
        side_walls = getattr(model.box, "side_walls", "rough")
        refused = (
            ("contact.normal_reading", model.contact.normal_reading,
             model.contact.normal_reading != "linear",
             "the power15 reading exists only in the custom style gran/distance, not on "
             "engine 'liggghts'"),
            ("packing.normal_reading", model.packing.normal_reading,
             model.packing.normal_reading not in (None, "linear"),
             "the power15 reading exists only in the custom style gran/distance, not on "
             "engine 'liggghts'"),
            ("contact.cohesion_n", model.contact.cohesion_n, model.contact.cohesion_n != 0.0,
             "cohesion exists only in the custom style gran/distance, not on engine 'liggghts'"),
            ("box.side_walls", side_walls, side_walls != "rough",
             "frictionless side walls exist only in the custom style gran/distance, not on "
             "engine 'liggghts'"),
            ("output.visual_tests", model.output.visual_tests, bool(model.output.visual_tests),
             "the visual frames need LAMMPS's compute pair/local; not available on engine "
             "'liggghts'"),
            ("shear.ramp_m", model.shear.ramp_m, model.shear.ramp_m is not None,
             "the box's start-up ramp is built only in the LAMMPS shear deck, not on engine "
             "'liggghts'"),
            ("shear.tangential_damping_ratio", getattr(model.shear, "tangential_damping_ratio", None),
             getattr(model.shear, "tangential_damping_ratio", None) is not None
             and any(laws.law(name).takes("hertz_working_force_n") for name in model.study.laws),
             "LIGGGHTS's Hertz damping is one restitution coefficient for both dashpots: "
             "a tangential ratio of its own is not built on engine 'liggghts'"),
        )
        for field, value, bad, reason in refused:
            if bad:
                return Refusal(field, value, reason)
        for field, name, h in damping_ratios(model):
            if (why := damping_refusal(name, h)) is not None:
                return Refusal(field, h, why)
        return None

    def adapt_context(self, case, context: dict, contact_spec, stage: str) -> dict:
        """The context of a stage (shearbox.run.deck) made LIGGGHTS's: its contact lines,
        contacts counted by contact/atom and the contact-force dumps the sliding share is
        counted from, the rotational energy of discs, no stability windows or visual
        frames, and the criteria loops' counts."""
        spec = contact_spec()
        d_w = case.wall_disc_diameter_m
        wall = case.wall_areal_density() * units.disc_area(d_w)
        masses = {1: case.grain_mass(case.d50_m), 2: wall, 3: wall, 4: wall}
        if "plate_areal_density" in context:
            masses[4] = context["plate_areal_density"] * units.disc_area(d_w)
        ctx = dict(context)
        ctx.update({
            "pair_lines": contact_lines(spec, case.grain_mass(case.d50_m), masses),
            "erotate_factor": EROTATE_FACTOR, "end_marker": END_MARKER,
            # contacts counted by contact/atom: no sliding count (templates/liggghts/measure.lmp.j2)
            "pair_output": False,
        })
        if stage in ("pack", "compact"):
            # no fix halt: runs of check_every steps, the criterion checked after each
            ctx["n_checks"] = math.ceil(ctx["max_steps"] / ctx["check_every"])
        if stage in ("compact", "shear"):
            # the contact forces the sliding share is counted from (runfolder.sliding_source):
            # once after the compaction (a run of no steps), at every segment end of the shear
            dump = rawfiles.CONTACT_DUMPS[stage]
            ctx.update({"contacts_file": rawfiles.SEGMENT_FILES.get(dump, dump) if stage == "shear" else dump,
                        "contacts_every": 1 if stage == "compact" else ctx["segment_steps"]})
        if stage == "shear":
            # no stability windows (templates/liggghts/shear.lmp.j2 has none) nor visual frames
            ctx.update({"visual_every": 0})
        return ctx


LIGGGHTS = Liggghts()
