"""Case -> template context (all arithmetic is here) -> rendered LAMMPS decks.

Three stages, three decks (templates/*.lmp.j2, sharing base.lmp.j2):

* ``in.pack``   (per specimen): the random cloud in a tall container falls under gravity
  with the packing law until settled -> packed.data
* ``in.compact`` (per test): the assembled box (shearbox.physics.geometry) with the plate loaded
  by sigma W t until compacted -> compacted.data, compact.raw
* ``in.shear``  (per test): the lower half moves at V -> shear.raw, sheared.data

Stage criteria (documented in docs/method.md) are rendered as LAMMPS ``fix halt``
conditions; the numbers they compare with are computed here.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path

from shearbox import units
from shearbox.io import rawfiles
from shearbox.physics import geometry, laws, particles, travel
from shearbox.provenance import version
from shearbox.model.case import VISUAL_FRAMES, Case, CaseError, SpecimenSpec, TestSpec, pour_contact
from shearbox.physics.laws import ContactSpec, pair_commands
from shearbox.io.templating import environment
from shearbox.untrusted import control_characters, shown


WALL_TYPES = (geometry.LOWER, geometry.UPPER, geometry.PLATE)


class DeckError(CaseError):
    """Text that would reach a deck holds a control character (shearbox.untrusted)."""


#: where the context's strings that come from outside shearbox came from, for messages
CONTEXT_ORIGINS = {"source": "the case file's path", "title": "the test or specimen id"}


def check_context(template: str, context: dict) -> None:
    """Refuse (DeckError, one line) any string in the template context, at any depth, that
    holds a line break or another control character: LAMMPS would read what follows a line
    break as a command of its own. Lines of a deck travel as lists of strings."""

    def walk(value, where: str, key: str) -> None:
        if isinstance(value, os.PathLike):
            value = os.fspath(value)
        if isinstance(value, str):
            if found := control_characters(value):
                source = context.get("source")
                raise DeckError(shown(source) if isinstance(source, str) else "<deck>",
                                f"{template}: {where} ({CONTEXT_ORIGINS.get(key, 'a template value')})",
                                value, f"holds {', '.join(found)}; LAMMPS would read a line "
                                "break as the start of a command of its own, so no deck is "
                                "written from it")
        elif isinstance(value, dict):
            for k, v in value.items():
                walk(k, f"{where} key", key)
                walk(v, f"{where}[{k!r}]", key)
        elif isinstance(value, (list, tuple, set, frozenset)):
            for i, v in enumerate(value):
                walk(v, f"{where}[{i}]", key)

    for key, value in context.items():
        walk(key, "context key", key)
        walk(value, key, key)


def render(template: str, context: dict) -> str:
    check_context(template, context)
    return environment().get_template(template).render(**context)


# --------------------------------------------------------------------------- figures
def mean_grain_mass(case: Case) -> float:
    """Mean mass of a grain of the uniform diameter distribution."""
    p = case.model.particles
    return (units.areal_density(p.density_kg_m3, p.thickness_m) * math.pi
            * particles.mean_squared_diameter(p.d_min_m, p.d_max_m) / 4.0)


def ke_scale(case: Case, n: int, gravity: float) -> float:
    """N m50 g d50: the energy scale of the settling criteria (m50: mass of a d50 grain)."""
    return n * case.grain_mass(case.d50_m) * gravity * case.d50_m


def contact_spec(case: Case, law: str, damping: float, working_force_n: float | None,
                 tangential_damping: float | None = None) -> ContactSpec:
    """The law's ContactSpec, with only the options that act under it (its record's
    ``options``; ContactSpec refuses the others): mass, xi and the walls group for the
    distance law (the walls group with mass neighbor only), the Hertz match for
    hertz_mindlin, the reference mass for the pair granular laws. The case file refuses a
    contact key that no law of its study uses (shearbox.model.case). ``tangential_damping``:
    the tangential dashpot's ratio where it is not ``damping``."""
    c = case.model.contact
    takes = laws.law(law).takes
    hertz_force = c.hertz_working_force_n or working_force_n
    radius = c.hertz_reference_radius_m or case.d50_m / 2
    return ContactSpec(
        law=law, kn_n_per_m=c.kn_n_per_m, ks_n_per_m=c.ks_n_per_m, mu=c.mu,
        damping_ratio_normal=damping,
        damping_ratio_tangential=damping if tangential_damping is None else tangential_damping,
        max_contact_distance_m=case.model.particles.d_max_m,
        mass=c.mass if takes("mass") else None, xi=c.xi if takes("xi") else None,
        cohesion_n=c.cohesion_n,
        hertz_working_force_n=hertz_force if takes("hertz_working_force_n") else None,
        hertz_reference_radius_m=radius if takes("hertz_reference_radius_m") else None,
        # only used where h exceeds what damping tsuji can give (pouring, h = 1):
        # matched exactly for two d50 grains
        reference_mass_kg=(0.5 * case.grain_mass(case.d50_m) if takes("reference_mass_kg")
                           else None),
        # walls and plate count as the grain's own mass in eq. (7) only (laws.py)
        wall_group="walls" if takes("wall_group") and c.mass == "neighbor" else None,
        # the pair granular laws refuse "power15" (so does the case file)
        normal_reading=c.normal_reading,
    )


#: the LAMMPS group of the box's vertical side walls, when they are smooth (box.side_walls)
SIDE_WALL_GROUP = "sides"


def test_contact_spec(case: Case, test: TestSpec) -> ContactSpec:
    """Compaction and shear: the test's law, h otherwise, hertz matched at sigma d50 t;
    smooth side walls where the case asks for them."""
    case = case.for_law(test.law)
    force = test.sigma_pa * case.d50_m * case.model.particles.thickness_m
    shear = case.model.shear
    spec = contact_spec(case, test.law, shear.damping_ratio, force, shear.tangential_damping_ratio)
    if case.model.box.side_walls == "smooth":
        spec = dataclasses.replace(spec, smooth_group=SIDE_WALL_GROUP)
    return spec


def side_wall_slabs(case: Case) -> list[tuple[str, float, float]]:
    """(region name, x_lo, x_hi) of the two slabs that hold the side walls' columns of
    discs (centres at x = -d_w/2 and W + d_w/2, above the bottom row; the flanges start
    1.5 d_w out): the compaction deck groups the atoms inside them, before anything moves."""
    d_w = case.wall_disc_diameter_m
    width = case.model.box.width_m
    return [(name, x - d_w / 4, x + d_w / 4)
            for name, x in (("side_left", -d_w / 2), ("side_right", width + d_w / 2))]


def packing_contact_spec(case: Case, n: int) -> ContactSpec:
    """Packing: the packing law, h while pouring; hertz matched at the mean geostatic
    stress of the settled specimen (rho_s phi g h/2) times d50 t."""
    m = case.model
    # phi cancels out of the stress (h goes as 1/phi) but for rounding; the dense-packing
    # fraction keeps the decks' stiffness to the last digit
    phi = particles.DENSE_RANDOM_AREA_FRACTION
    height = n * mean_grain_mass(case) / (units.areal_density(m.particles.density_kg_m3,
                                                              m.particles.thickness_m)
                                           * phi * m.box.width_m)
    stress = m.particles.density_kg_m3 * phi * m.packing.gravity_m_s2 * height / 2
    force = stress * case.d50_m * m.particles.thickness_m
    spec = contact_spec(case, m.packing.law, m.packing.damping_ratio, force)
    kn, ks, reading = pour_contact(case)
    return dataclasses.replace(spec, kn_n_per_m=kn, ks_n_per_m=ks, normal_reading=reading)


def _common(case: Case, spec: ContactSpec, dt: float, n: int, gravity: float) -> dict:
    m = case.model
    pair_lines = pair_commands(spec)
    # wall-wall pairs never interact: every pair of wall types, each type with itself too
    exclude = [(a, b) for i, a in enumerate(WALL_TYPES) for b in WALL_TYPES[i:]]
    return {
        "version": version(), "source": case.source,
        "thickness": m.particles.thickness_m,
        "grain_areal_density": units.areal_density(m.particles.density_kg_m3, m.particles.thickness_m),
        "wall_areal_density": case.wall_areal_density(),
        "law": spec.law, "law_note": spec.record.note, "pair_lines": pair_lines,
        "gran_distance": spec.record.gran_distance, "pair_output": spec.record.pair_output,
        "skin": 0.1 * m.particles.d_max_m, "exclude_pairs": exclude, "dt": dt,
        "gravity": gravity, "ke_scale": ke_scale(case, n, m.packing.gravity_m_s2),
        "snapshot_every": 0, "snapshot_pattern": "",
        "side_slabs": [], "side_group": SIDE_WALL_GROUP,
    }


def _thermo_every(max_steps: int) -> int:
    return max(100, max_steps // 200)


def pack_context(case: Case, specimen: SpecimenSpec) -> dict:
    m = case.model
    p = m.packing
    dt = case.packing_dt_s
    ctx = _common(case, packing_contact_spec(case, specimen.n_particles), dt,
                  specimen.n_particles, p.gravity_m_s2)
    max_steps = math.ceil(p.max_time_s / dt)
    ctx.update({
        "title": f"shearbox packing of specimen {specimen.specimen_id}",
        "wall_groups": [("lower", [2]), ("upper", [3]), ("walls", [2, 3])],
        "data_in": rawfiles.INITIAL_DATA, "data_out": rawfiles.part(rawfiles.PACKED_DATA),
        "restart_in": "",
        "ke_ratio": p.ke_ratio, "min_time": p.min_time_s,
        "check_every": p.check_every_steps, "max_steps": max_steps,
        "thermo_every": _thermo_every(max_steps),
    })
    return ctx


def _test_context(case: Case, test: TestSpec, stage: str) -> dict:
    case = case.for_law(test.law)     # the law's own [per_law] keys, where it has them
    m = case.model
    n = test.specimen.n_particles
    spec = test_contact_spec(case, test)
    ctx = _common(case, spec, m.time.dt_s, n, m.packing.gravity_m_s2)
    width = m.box.width_m
    d_w = case.wall_disc_diameter_m
    n_bottom = geometry.bottom_count(width, d_w)
    n_plate = geometry.plate_count(width, d_w, case.plate_gap_m)
    load = units.stress_to_force(test.sigma_pa, width, m.particles.thickness_m)
    ctx.update({
        "wall_groups": [("lower", [2]), ("upper", [3]), ("plate", [4]), ("walls", [2, 3, 4])],
        "bottom_first": n + 1, "bottom_last": n + n_bottom,
        "n_plate": n_plate, "load": load, "plate_mass": case.plate_mass_kg,
        "plate_areal_density": case.plate_mass_kg / n_plate / units.disc_area(d_w), "load_per_disc": -load / n_plate,
        "bottom_x0": width / 2,   # the bottom row is symmetric about x = W/2 (geometry.row)
        "record_every": m.output.record_every_steps,
        "raw_columns": rawfiles.RAW_COLUMNS,
    })
    if stage == "compact":
        c = m.compaction
        max_steps = math.ceil(c.max_time_s / m.time.dt_s)
        ctx.update({
            "title": f"shearbox compaction of test {test.test_id}",
            # smooth side walls: grouped here, before anything moves; the restart keeps the
            # group for the shear
            "side_slabs": side_wall_slabs(case) if m.box.side_walls == "smooth" else [],
            "data_in": rawfiles.ASSEMBLED_DATA, "data_out": rawfiles.part(rawfiles.COMPACTED_DATA),
            "restart_in": "", "restart_out": rawfiles.part(rawfiles.COMPACTED_RESTART),
            "raw_file": rawfiles.RAW_FILES["compact"],
            "series_csv": rawfiles.SERIES_FILES["compact"],
            "print_mode": "file",
            "force_tolerance": c.force_tolerance, "plate_speed": c.plate_speed_m_s,
            "ramp_time": c.ramp_time_s,
            "ke_ratio": c.ke_ratio, "min_time": c.min_time_s,
            "check_every": max(1, round(c.window_s / m.time.dt_s)), "max_steps": max_steps,
            "thermo_every": _thermo_every(max_steps),
        })
    else:
        s = m.shear
        plan = shear_plan(case)
        ctx.update({
            "title": f"shearbox shear of test {test.test_id}",
            "data_in": rawfiles.COMPACTED_DATA,
            # the shear in segments, one process each, the stop rule checked between them
            # (run_shear): each segment writes its outputs afresh (rawfiles.SEGMENT_FILES)
            "restart_in": rawfiles.COMPACTED_RESTART, "segment_restart": rawfiles.SEGMENT_RESTART,
            "first_segment_end": plan.segment_ends()[0],
            "check_stop": s.stop == "critical_state",
            "data_out": rawfiles.part(rawfiles.SHEARED_DATA) if m.output.keep_final_data else "",
            "raw_file": rawfiles.SEGMENT_FILES[rawfiles.RAW_FILES["shear"]],
            "series_csv": rawfiles.SERIES_FILES["shear"],
            "print_mode": "file",
            "velocity": s.velocity_m_s, "shear_distance": s.distance_m,
            "ramp_steps": plan.ramp_steps, "ramp_distance": s.ramp_m,
            "segment_steps": plan.segment_steps, "max_steps": plan.max_steps,
            "thermo_every": _thermo_every(plan.max_steps),
            # stability diagnostics windows (templates/diagnostics.lmp.j2)
            **diagnostics_context(plan.max_steps),
        })
        if m.output.snapshots:
            ctx["snapshot_every"] = m.output.snapshot_every_steps
            ctx["snapshot_pattern"] = f"{rawfiles.SNAPSHOTS_DIR}/{rawfiles.SNAPSHOT_DUMPS}"
        ctx.update(visual_context(case, test, plan))   # templates/visual.lmp.j2
    return ctx


def diagnostics_context(max_steps: int, windows: int = rawfiles.WINDOWS,
                        steps: int = rawfiles.WINDOW_STEPS) -> dict:
    """The numbers of templates/diagnostics.lmp.j2: ``steps`` consecutive steps of every
    pair dumped at ``windows`` evenly spaced points of a shear of ``max_steps`` (read back
    by shearbox.reduction.diagnostics, docs/stability.md). A window starts every ``diag_period`` steps;
    the dump's next step after the last window is one beyond any run
    (``diag_beyond_run``), so a resumed shear writes no more."""
    period = max(steps + 1, max_steps // (windows + 1))
    return {"diag_period": period, "diag_steps": steps, "diag_windows": windows,
            "diag_last_in_window": steps - 1, "diag_beyond_run": 2 * max_steps + 1,
            "diag_file": rawfiles.SEGMENT_FILES[rawfiles.DIAG_FILE]}


def visual_every_steps(case: Case, plan: "ShearPlan") -> int:
    """Steps between visual frames: the divisor of the segment's steps nearest (in ratio)
    to output.visual_every_m (default shear.distance_m / VISUAL_FRAMES), so that every
    segment of the shear, and so the shear where the stop rule ends it, ends on a frame."""
    m = case.model
    step_m = m.shear.velocity_m_s * m.time.dt_s
    wanted = (m.output.visual_every_m or m.shear.distance_m / VISUAL_FRAMES) / step_m
    n = plan.segment_steps
    small = [d for d in range(1, math.isqrt(n) + 1) if n % d == 0]
    divisors = sorted(set(small + [n // d for d in small]))
    return min(divisors, key=lambda d: (abs(math.log(d / max(wanted, 1.0))), d))


def visual_context(case: Case, test: TestSpec, plan: "ShearPlan") -> dict:
    """templates/visual.lmp.j2: empty (visual_every 0) unless the case asks for this
    test's frames (output.visual_tests)."""
    if not case.visual(test.test_id):
        return {"visual_every": 0}
    case = case.for_law(test.law)
    every = visual_every_steps(case, plan)
    return {"visual_every": every, "visual_window_s": every * case.model.time.dt_s,
            "visual_atoms": f"{rawfiles.VISUAL_DIR}/{rawfiles.VISUAL_ATOMS.format(step='*')}",
            "visual_contacts": f"{rawfiles.VISUAL_DIR}/{rawfiles.VISUAL_CONTACTS.format(step='*')}"}


def compact_context(case: Case, test: TestSpec) -> dict:
    return _test_context(case, test, "compact")


def shear_context(case: Case, test: TestSpec) -> dict:
    return _test_context(case, test, "shear")




@dataclass(frozen=True)
class ShearPlan:
    """How the shear stage is cut into segments (each one LAMMPS process)."""

    segment_steps: int     # steps of every segment but perhaps the last
    max_steps: int         # steps to the hard limit shear.distance_m
    ramp_steps: int = 0    # steps over which the box speeds up from rest (0: none)

    def segment_ends(self, after: int = 0) -> list[int]:
        """The steps at which the segments end, beyond step ``after`` (the last one at
        the hard limit)."""
        ends = list(range(self.segment_steps, self.max_steps, self.segment_steps))
        return [e for e in ends + [self.max_steps] if e > after]


def shear_plan(case: Case) -> ShearPlan:
    m = case.model
    step_m = m.shear.velocity_m_s * m.time.dt_s
    ramp = travel.ramp_steps(m.shear.ramp_m, step_m)
    max_steps = math.ceil(travel.steps_to_travel(m.shear.distance_m, step_m, ramp) - 1e-9)
    # a whole number of records a segment, so that no segment starts between two records
    every = m.output.record_every_steps
    # a segment longer than the whole shear is the whole shear: capped before rounding, so
    # that a segment_m of any size (1e300 m included) stays a finite number of steps
    segment_steps = min(m.shear.segment_m / step_m, max_steps + every)
    segment = max(every, round(segment_steps / every) * every)
    return ShearPlan(segment_steps=min(segment, max_steps), max_steps=max_steps, ramp_steps=ramp)


def stage_steps(case: Case, stage: str) -> int:
    """The most steps a stage runs (the progress bar's total)."""
    m = case.model
    if stage == "pack":
        return math.ceil(m.packing.max_time_s / case.packing_dt_s)
    if stage == "compact":
        return math.ceil(m.compaction.max_time_s / m.time.dt_s)
    return shear_plan(case).max_steps


# --------------------------------------------------------------------------- files
def _engine_render(case: Case, template: str, context: dict, spec, stage: str) -> str:
    """The stage's deck as the case's engine has it: its template (Engine.template) and
    the context made its own (Engine.adapt_context; ``spec`` gives the stage's
    ContactSpec, computed only for an engine that writes its own contact lines)."""
    engine = case.engine
    return render(engine.template(template), engine.adapt_context(case, context, spec, stage))


def write_pack_deck(case: Case, specimen: SpecimenSpec, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / rawfiles.DECKS["pack"]).write_text(_engine_render(
        case, "pack.lmp.j2", pack_context(case, specimen),
        lambda: packing_contact_spec(case, specimen.n_particles), "pack"))


def write_test_decks(case: Case, test: TestSpec, folder: Path,
                     skip: tuple[str, ...] = ()) -> None:
    """in.compact and in.shear; stages named in ``skip`` (already run) keep their deck,
    which is the record of what was run."""
    case = case.for_law(test.law)
    folder.mkdir(parents=True, exist_ok=True)
    if "compact" not in skip:
        (folder / rawfiles.DECKS["compact"]).write_text(_engine_render(
            case, "compact.lmp.j2", compact_context(case, test),
            lambda: test_contact_spec(case, test), "compact"))
    if "shear" not in skip:
        (folder / rawfiles.DECKS["shear"]).write_text(_engine_render(
            case, "shear.lmp.j2", shear_context(case, test),
            lambda: test_contact_spec(case, test), "shear"))
    if case.model.output.snapshots:
        (folder / rawfiles.SNAPSHOTS_DIR).mkdir(exist_ok=True)
    if case.visual(test.test_id):
        (folder / rawfiles.VISUAL_DIR).mkdir(exist_ok=True)


def initial_specimen(case: Case, specimen: SpecimenSpec) -> tuple[geometry.Atoms, dict]:
    """The random cloud and the packing container, and the box bounds around them."""
    m = case.model
    p = m.particles
    cloud = geometry.random_cloud(specimen.n_particles, p.d_min_m, p.d_max_m, m.box.width_m,
                                  m.packing.fill_fraction, specimen.seed)
    top = float(max(cloud.y + cloud.diameter / 2))
    d_w = case.wall_disc_diameter_m
    walls = geometry.packing_container(m.box.width_m, top + p.d_max_m, d_w)
    atoms = geometry.Atoms.concat([cloud, walls])
    margin = 2 * p.d_max_m
    bounds = {"xlo": -d_w - margin, "xhi": m.box.width_m + d_w + margin,
              "ylo": -d_w - margin, "yhi": top + p.d_max_m + margin,
              "zlo": -0.5 * p.d_max_m, "zhi": 0.5 * p.d_max_m}
    return atoms, bounds


def areal_densities(case: Case) -> dict[int, float]:
    p = case.model.particles
    wall = case.wall_areal_density()
    n_plate = geometry.plate_count(case.model.box.width_m, case.wall_disc_diameter_m, case.plate_gap_m)
    plate = case.plate_mass_kg / n_plate / units.disc_area(case.wall_disc_diameter_m)
    return {geometry.GRAIN: units.areal_density(p.density_kg_m3, p.thickness_m),
            geometry.LOWER: wall, geometry.UPPER: wall, geometry.PLATE: plate}


def write_initial_data(case: Case, specimen: SpecimenSpec, folder: Path) -> None:
    atoms, bounds = initial_specimen(case, specimen)
    geometry.write_data(folder / rawfiles.INITIAL_DATA, atoms, bounds, areal_densities(case),
                        title=f"shearbox initial cloud {specimen.specimen_id} (seed {specimen.seed})")
