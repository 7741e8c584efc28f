"""Parameter sweeps: one base case file, a list of named variants, one tidy table.

A variant is a name and a set of dotted-key overrides of the case file
(``{"time.dt_s": 1e-6, "shear.velocity_m_s": 0.001}``). For each variant this module

1. merges the overrides into the base file's TOML tables (before validation, so every
   variant is checked exactly as a case file would be) and writes the result to
   ``OUT/<variant>/case.toml`` (so ``shearbox run OUT/<variant>/case.toml -o OUT/<variant>``
   reproduces it by hand);
2. builds and runs it with :func:`shearbox.run.local.run_study` into ``OUT/<variant>/``
   (resumable: finished stages are never rerun, so a finished variant costs nothing);
3. analyses it (:func:`shearbox.reduction.analysis.analyze_run`) and collects one row per
   (variant, law) into ``OUT/sweep.csv``.

Variants whose packing deck is the same as the base case's share one packed specimen: it
is packed once in ``OUT/_specimens/`` and copied into each variant's run folder before its
run (study.adopt_specimens compares the decks, so a change of the contact stiffness whose
pour is scaled back by packing.stiffness_scale shares it too).

Cost is measured two ways: wall seconds of LAMMPS (compaction + shear, from each test's
status.json; the machine may be shared, so these are noisy) and atom-steps (atoms x steps,
independent of the machine's load).
"""

from __future__ import annotations

import argparse
import copy
import fnmatch
import json
import math
import re
import time
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from shearbox import paths
from shearbox.io import rawfiles
from shearbox.physics import laws
from shearbox.model import cost
from shearbox.storage import runfolder
from shearbox.reduction import analysis, diagnostics, statistics
from shearbox.model.case import (CONTACT_OPTIONS, Case, CaseModel, TimeStepWarning, flatten,
                                 merge_overrides, set_dotted,
                                 parse_case)
from shearbox.errors import ShearboxError
from shearbox.run import local, stages, study
from shearbox.untrusted import control_characters, shown

#: the sweep's table of every variant found on disk, in its output folder
SWEEP_TABLE = "sweep.csv"

#: a variant's name becomes a folder name and enters the decks' source line: letters,
#: digits and . _ + - only, not starting with '_' (OUT/_specimens is the shared packing)
VARIANT_NAME = re.compile(r"[A-Za-z0-9.+-][A-Za-z0-9._+-]*")


@dataclass(frozen=True)
class Variant:
    name: str
    overrides: dict[str, Any] = field(default_factory=dict)
    note: str = ""

    def __post_init__(self):
        if not VARIANT_NAME.fullmatch(self.name or "") or self.name in (".", ".."):
            raise ValueError(f"variant name {self.name!r}: must be non-empty, of letters, "
                             "digits and . _ + - only (no '/', '\\', spaces or control "
                             "characters), and not start with '_'")


# --------------------------------------------------------------------------- overrides
def variant_raw(base_path: str | Path, overrides: dict[str, Any]) -> dict:
    raw = tomllib.loads(paths.read_text(Path(base_path), "case file"))
    return _without_unused_contact_keys(merge_overrides(raw, overrides), overrides)


def _without_unused_contact_keys(raw: dict, overrides: dict[str, Any]) -> dict:
    """The base file's contact keys serve the base's laws (``xi`` and ``mass`` its distance
    law); a variant that narrows ``study.laws`` leaves out those that none of its own laws
    uses, which the case check would otherwise refuse. A key the variant sets itself stays,
    and is refused there if it acts under none of the variant's laws."""
    contact = raw.get("contact")
    if not isinstance(contact, dict):
        return raw
    defaults = CaseModel()
    study_table = raw.get("study", {}) if isinstance(raw.get("study"), dict) else {}
    packing = raw.get("packing", {}) if isinstance(raw.get("packing"), dict) else {}
    names = [*study_table.get("laws", defaults.study.laws),
             packing.get("law", defaults.packing.law)]
    try:
        records = [laws.law(name) for name in names]
    except ValueError:
        return raw   # an unknown law: the case check names it
    for key, option in CONTACT_OPTIONS.items():
        if key in contact and f"contact.{key}" not in overrides \
                and not any(record.takes(option) for record in records):
            del contact[key]
    return raw


def variant_case(base_path: str | Path, variant: Variant) -> Case:
    """The validated Case of one variant (time-step warnings are kept in case.warnings)."""
    raw = variant_raw(base_path, variant.overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, f"{base_path} + variant {variant.name}")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".eE") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value)   # a JSON string is a valid TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as TOML")


def to_toml(raw: dict) -> str:
    """A case dict (top-level tables of scalars and lists) as TOML text."""
    lines = []
    for name, table in raw.items():
        if not isinstance(table, dict):
            lines.append(f"{name} = {_toml_value(table)}")
    for name, table in raw.items():
        if isinstance(table, dict):
            lines += ["", f"[{name}]"]
            for key, value in table.items():
                if isinstance(value, dict):
                    raise TypeError(f"nested table {name}.{key} is not supported")
                lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines).lstrip("\n") + "\n"


# --------------------------------------------------------------------------- sweep files
class SweepError(ShearboxError, ValueError):
    """A bad sweep file: one line naming the file, the field, its value and why."""

    def __init__(self, file: str | Path, field: str, value: Any, reason: str,
                 line: str | None = None):
        self.file, self.field, self.value, self.reason = str(file), field, value, reason
        super().__init__(line or f"{shown(str(file))}: {field} = {value!r}: {reason}")


#: keys of a sweep file's [sweep] table
SWEEP_KEYS = ("base", "description", "share_packing")
#: keys of a variant table that are not overrides
VARIANT_KEYS = ("note",)


@dataclass(frozen=True)
class SweepFile:
    """A parsed sweep file: the base case file and the variants (``common`` already
    merged into each)."""

    path: Path
    base: Path
    variants: list[Variant]
    description: str = ""
    share_packing: bool = True
    common: dict[str, Any] = field(default_factory=dict)


def _table(path: Path, raw: dict, name: str, required: bool = False) -> dict:
    value = raw.get(name)
    if value is None:
        if required:
            raise SweepError(path, name, None, f"missing: a sweep file needs a [{name}] table")
        return {}
    if not isinstance(value, dict):
        raise SweepError(path, name, value, "must be a table")
    return value


def load_sweep(path: str | Path) -> SweepFile:
    """Read and check a sweep file (format: docs/analysis.md, "Sweep files"), and check
    every variant's case as a case file would be, before anything runs: a mistake in the
    fifth variant is found before the first has cost an hour.

    Errors name the sweep file, the field (``variants.NAME.KEY``), its value and why."""
    path = Path(path)
    if found := control_characters(str(path)):
        raise SweepError("<sweep file>", "path", str(path), f"holds {', '.join(found)}: "
                         "the name is written into every deck; rename the file")
    if path.is_dir():
        raise SweepError(path, "file", str(path), "is a folder, not a sweep file (TOML: [sweep] "
                         "base = CASE.toml, [variants.NAME])")
    try:
        raw = tomllib.loads(paths.read_text(path, "sweep file"))  # TextFileError: one line
    except FileNotFoundError:
        raise SweepError(path, "file", str(path), "no such file") from None
    except OSError as error:
        raise SweepError(path, "file", str(path), f"cannot be read: {error.strerror or error}") from None
    except tomllib.TOMLDecodeError as error:
        raise SweepError(path, "file", str(path), f"not valid TOML: {error}") from None
    for key in raw:
        if key not in ("sweep", "common", "variants"):
            raise SweepError(path, key, raw[key], "unknown table (a sweep file has [sweep], "
                             "[common] and [variants.NAME])")
    head = _table(path, raw, "sweep", required=True)
    for key in head:
        if key not in SWEEP_KEYS:
            raise SweepError(path, f"sweep.{key}", head[key],
                             f"unknown key (known: {', '.join(SWEEP_KEYS)})")
    base_text = head.get("base")
    if not isinstance(base_text, str) or not base_text:
        raise SweepError(path, "sweep.base", base_text,
                         "must name the base case file (a path relative to the sweep file)")
    base = (path.parent / base_text).resolve() if not Path(base_text).is_absolute() \
        else Path(base_text)
    if not base.is_file():
        raise SweepError(path, "sweep.base", base_text, f"no such case file ({base})")
    share = head.get("share_packing", True)
    if not isinstance(share, bool):
        raise SweepError(path, "sweep.share_packing", share, "must be true or false")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise SweepError(path, "sweep.description", description, "must be a string")
    common = flatten(_table(path, raw, "common"))
    tables = _table(path, raw, "variants", required=True)
    if not tables:
        raise SweepError(path, "variants", {}, "no variant: add a [variants.NAME] table")
    try:
        base_raw = tomllib.loads(paths.read_text(base, "case file"))
    except OSError as error:
        raise SweepError(path, "sweep.base", base_text,
                         f"cannot be read: {error.strerror or error}") from None
    except tomllib.TOMLDecodeError as error:
        raise SweepError(path, "sweep.base", base_text, f"not valid TOML: {error}") from None
    variants = []
    for name, table in tables.items():
        where = f"variants.{name}"
        if not isinstance(table, dict):
            raise SweepError(path, where, table, "must be a table of overrides")
        note = table.get("note", "")
        if not isinstance(note, str):
            raise SweepError(path, f"{where}.note", note, "must be a string")
        overrides = {**common, **flatten(
            {k: v for k, v in table.items() if k not in VARIANT_KEYS})}
        try:
            variant = Variant(name, overrides, note)
        except ValueError as error:
            raise SweepError(path, where, name, str(error).split(": ", 1)[-1]) from None
        case_tables = tuple(CaseModel.model_fields)
        for key, value in overrides.items():
            if key.split(".")[0] not in case_tables:
                hint = (f"; a variant name with a dot must be quoted, "
                        f'[variants."{name}.{key.split(".")[0]}"]'
                        if isinstance(table.get(key.split(".")[0]), dict) else "")
                raise SweepError(path, f"{where}.{key}", value,
                                 f"not a key of a case table ({', '.join(case_tables)}){hint}")
        merged = copy.deepcopy(base_raw)
        for key, value in overrides.items():
            try:
                set_dotted(merged, key, value)
            except ValueError as error:
                raise SweepError(path, f"{where}.{key}", value, str(error)) from None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TimeStepWarning)
                # named as the sweep file's table: the case error then reads
                # "SWEEP.toml [variants.NAME] on BASE: shear.velocity_mm_s = 5: unknown key"
                parse_case(_without_unused_contact_keys(merged, overrides),
                           f"{path} [{where}] on {base_text}")
        except ValueError as error:     # CaseError and pydantic's: field, value, reason
            # the case's own line already names this file, the variant, field and value
            raise SweepError(path, where, name, str(error), line=str(error)) from None
        variants.append(variant)
    return SweepFile(path=path, base=base, variants=variants, description=description,
                     share_packing=share, common=common)


# --------------------------------------------------------------------------- running
def _data_atoms(path: Path) -> int | None:
    try:
        with path.open() as fh:
            for _ in range(10):
                words = fh.readline().split()
                if len(words) == 2 and words[1] == "atoms":
                    return int(words[0])
    except FileNotFoundError:
        return None
    return None


def test_costs(run_dir: Path) -> pd.DataFrame:
    """Per test: LAMMPS wall seconds and steps of compaction and shear, the atom count,
    and atom-steps."""
    rows = []
    for folder in sorted(runfolder.tests_dir(run_dir).glob("*")):
        status = runfolder.read_status(folder)
        meta = runfolder.read_test(folder).as_dict()
        n_atoms = (_data_atoms(folder / rawfiles.ASSEMBLED_DATA)
                   or _data_atoms(folder / rawfiles.COMPACTED_DATA))
        wall, steps = status.wall_s, status.steps
        total_steps = sum(int(steps.get(s, 0) or 0) for s in ("compact", "shear"))
        rows.append({
            "test_id": meta["test_id"], "law": meta["law"],
            "compact_wall_s": float(wall.get("compact", math.nan)),
            "shear_wall_s": float(wall.get("shear", math.nan)),
            "compact_steps": int(steps.get("compact", 0) or 0),
            "shear_steps": int(steps.get("shear", 0) or 0),
            "n_atoms": n_atoms or 0,
            "atom_steps": (n_atoms or 0) * total_steps,
        })
    return pd.DataFrame(rows)


def matching_tests(case: Case, patterns: list[str]) -> list:
    """The case's tests whose id matches one of the glob patterns (none is an error here:
    a sweep's --tests may name specimens that only some variants shear)."""
    return [t for t in case.tests() if any(fnmatch.fnmatchcase(t.test_id, p) for p in patterns)]


def matching(case: Case, patterns: list[str] | None) -> list[str] | None:
    """The glob patterns of ``patterns`` that match one of the case's tests (None: every
    test)."""
    if patterns is None:
        return None
    return [p for p in patterns if matching_tests(case, [p])]


def check_patterns(base_path: Path, variants: list[Variant], patterns: list[str],
                   source: str | Path | None = None) -> None:
    """Refuse a --tests pattern that matches no test of any variant to be run (the error
    names ``source``, the sweep file, or else the base case)."""
    cases = [variant_case(base_path, v) for v in variants]
    for pattern in patterns:
        if not any(pattern in matching(case, [pattern]) for case in cases):
            example = cases[0].tests()[0].test_id if cases and cases[0].tests() else "none"
            raise SweepError(source or base_path, "--tests", pattern,
                             f"matches no test of the variants to be run (e.g. {example})")


def spent_wall_s(before: float | None, elapsed: float) -> float:
    """The wall time a variant's tests have taken, summed over the calls that did work: a
    sweep run specimen by specimen (--tests) calls once a specimen, and a call that finds
    its tests finished (under a second) adds nothing."""
    before = before or 0.0
    return round(before + elapsed, 2) if elapsed >= 1.0 or not before else before


def run_variant(base_path: Path, variant: Variant, out_dir: Path, shared: Path | None,
                jobs: int = 1, log=print, specimens_from: Path | None = None,
                patterns: list[str] | None = None) -> dict:
    """Write, build and run one variant; returns its record (also variant.json).
    ``specimens_from``: a run folder offered after the shared packing, for the specimens
    the shared packing does not hold (a variant with seeds of its own). ``patterns``:
    run only the tests whose id matches one of these globs (all where None), and the
    specimens they need."""
    folder = Path(out_dir) / variant.name
    folder.mkdir(parents=True, exist_ok=True)
    raw = variant_raw(base_path, variant.overrides)
    (folder / "case.toml").write_text(
        f"# variant {variant.name} of {base_path}: {json.dumps(variant.overrides)}\n"
        + to_toml(raw))
    case = variant_case(base_path, variant)
    record_path = folder / "variant.json"
    old = json.loads(record_path.read_text()) if record_path.exists() else {}
    study.build(case, folder)
    if shared is not None:
        # the shared packing's specimens, where the variant's packing deck is the same
        # (study.adopt_specimens: a variant whose pour differs packs its own)
        for line in study.adopt_specimens(case, folder, shared):
            if "will pack" in line:
                log(f"{variant.name}: {line}")
    if specimens_from is not None:
        # specimens already taken from the shared packing are passed over in silence
        for line in study.adopt_specimens(case, folder, Path(specimens_from)):
            log(f"{variant.name}: {line}")
    chosen = matching(case, patterns)
    start = time.monotonic()
    outcomes = [] if chosen == [] else local.run_study(
        case, folder, jobs=jobs, progress=False, log=lambda *_: None, patterns=chosen)
    elapsed = time.monotonic() - start
    failed = [o.name for o in outcomes if not o.ok]
    record = {
        "name": variant.name, "overrides": variant.overrides, "note": variant.note,
        "base": str(base_path), "case_warnings": list(case.warnings), "failed": failed,
        "run_wall_s": spent_wall_s(old.get("run_wall_s"), elapsed),
    }
    record_path.write_text(json.dumps(record, indent=2) + "\n")
    log(f"variant {variant.name}: {len(outcomes) - len(failed)}/{len(outcomes)} ok "
        f"in {elapsed:.1f} s" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return record


def settings_of(case: Case) -> dict:
    """The settings a sweep varies, as columns (SI)."""
    m = case.model
    return {
        "dt_s": m.time.dt_s, "dt_ratio": cost.case_dt_ratio(case),
        "velocity_m_s": m.shear.velocity_m_s, "shear_distance_m": m.shear.distance_m,
        "kn_n_per_m": m.contact.kn_n_per_m, "ks_n_per_m": m.contact.ks_n_per_m,
        "xi": m.contact.xi, "mass": m.contact.mass,
        "record_every_steps": m.output.record_every_steps,
        "n_particles": ";".join(str(s) for s in m.study.sizes),
        "seeds": ";".join(str(s) for s in m.study.seeds),
    }


#: the sweep table's columns that time a run: they differ between two runs of the same decks
TIMING_COLUMNS = ("wall_s", "shear_wall_s")


def compared_columns(old: pd.DataFrame, new: pd.DataFrame,
                     ignore: Iterable[str] = TIMING_COLUMNS) -> list[str]:
    """The columns two sweep tables are compared on: those of both, the variant's name
    and ``ignore`` aside."""
    skip = set(ignore) | {"variant"}
    return [c for c in old.columns if c in new.columns and c not in skip]


def changed_columns(old: pd.DataFrame, new: pd.DataFrame,
                    ignore: Iterable[str] = TIMING_COLUMNS) -> dict[str, list[str]]:
    """For each variant in both sweep tables (as read from their CSV files), the compared
    columns whose values are not the same: empty for a variant whose runs came out to
    every digit as before (two empty cells are the same)."""
    columns = compared_columns(old, new, ignore)
    old, new = old.set_index("variant"), new.set_index("variant")
    changed = {}
    for name in (n for n in old.index if n in new.index):
        a, b = old.loc[name, columns], new.loc[name, columns]
        changed[name] = [c for c in columns
                         if not ((pd.isna(a[c]) and pd.isna(b[c])) or a[c] == b[c])]
    return changed


def variant_stable(results: pd.DataFrame, complete: bool) -> bool | None:
    """Whether a variant's tests are stable (results: one row per test, with the
    diagnostics' ``stable`` and ``warnings``): False when any test has a finding (a
    warning: a blow-up, lost atoms, chatter, a failed stage), None (no verdict, an empty
    cell) while a test without a finding has not run to its end (queued, running, or
    stopped from outside: a scheduling fact, not one of the method), else whether every
    test is stable and complete."""
    if "stable" not in results.columns:
        return complete
    verdict = diagnostics.combined_verdict(diagnostics.stability_verdicts(results))
    return complete if verdict else verdict


def variant_rows(variant: str, settings: dict, results: pd.DataFrame, phi: pd.DataFrame,
                 costs: pd.DataFrame) -> list[dict]:
    """One row per law of one variant: settings, cost, phi, tau_f per load, stability.

    ``results``: analysis results (one row per test, with the diagnostics columns when
    present); ``phi``: the friction-angle table; ``costs``: :func:`test_costs`."""
    rows = []
    for law in sorted(results["law"].unique()):
        res = results[results["law"] == law]
        cost = costs[costs["law"] == law] if len(costs) else costs
        row = {"variant": variant, "law": law, **settings}
        row["n_tests"] = len(res)
        row["complete"] = bool(res["complete"].astype(bool).all())
        row["wall_s"] = float(cost[["compact_wall_s", "shear_wall_s"]].sum().sum()) if len(cost) else math.nan
        row["shear_wall_s"] = float(cost["shear_wall_s"].sum()) if len(cost) else math.nan
        row["atom_steps"] = int(cost["atom_steps"].sum()) if len(cost) else 0
        p = phi[phi["law"] == law]
        row["phi_origin_deg"] = float(p["phi_origin_deg"].mean()) if len(p) else math.nan
        done = res["complete"].astype(bool)
        for sigma, group in res.groupby("sigma_kpa"):
            # an incomplete test's largest tau is not a peak: no figure for that load
            finished = group[done[group.index]]
            row[f"tau_peak_{sigma:g}kpa"] = (float(finished["tau_peak_kpa"].mean())
                                             if len(finished) else math.nan)
            row[f"I_{sigma:g}kpa"] = float(group["inertial_number"].mean())
        if "tau_cv_kpa" in res.columns:
            # a steadier figure than the peak of a small specimen's noisy curve: eq. (10)
            # through the origin on the mean tau of the last window (shearbox.reduction.strength)
            # (statistics.usable: finished tests with a steady strength)
            ok = res[statistics.usable(res, "finished", "tau_cv_kpa").to_numpy()]
            fit = statistics.fit_through_origin(ok["sigma_kpa"], ok["tau_cv_kpa"])
            row["phi_residual_deg"] = fit.phi_deg
        row["inertial_number_max"] = float(res["inertial_number"].max())
        for column, how in (("chatter_share", "max"), ("max_overlap_share", "max"),
                            ("energy_ratio", "max")):
            if column in res.columns:
                values = pd.to_numeric(res[column], errors="coerce")
                row[column] = float(values.max()) if values.notna().any() else math.nan
        if "compaction_settled" in res.columns:
            row["compaction_settled"] = bool(res["compaction_settled"].fillna(False).astype(bool).all())
        row["stable"] = variant_stable(res, row["complete"])
        notes = []
        if "warnings" in res.columns:
            notes += [str(w) for w in res["warnings"] if isinstance(w, str) and w]
        notes += [f"{r['test_id']}: {r['incomplete_reason']}" for _, r in res.iterrows()
                  if not bool(r["complete"])]
        row["warnings"] = " | ".join(notes)
        rows.append(row)
    return rows


def collect(base_path: Path, variants: Iterable[Variant], out_dir: Path,
            log=print) -> pd.DataFrame:
    """The sweep table from the run folders as they are (no running). A variant whose
    folder holds no test that can be read (its build cut short) is named and left out,
    so that it costs the other variants' table nothing."""
    rows = []
    for variant in variants:
        folder = Path(out_dir) / variant.name
        if not runfolder.tests_dir(folder).is_dir():
            continue
        case = variant_case(base_path, variant)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = analysis.analyze_run(folder)
        except runfolder.RunFolderError as error:
            log(f"variant {variant.name}: left out of the table: {error}")
            continue
        rows += variant_rows(variant.name, settings_of(case), result.results, result.phi,
                             test_costs(folder))
    return pd.DataFrame(rows)


def run_sweep(base_path: str | Path, variants: list[Variant], out_dir: str | Path,
              jobs: int = 1, share_packing: bool = True, log=print,
              write_table: bool = True,
              specimens_from: str | Path | None = None,
              common: dict[str, Any] | None = None,
              patterns: list[str] | None = None) -> pd.DataFrame | None:
    """Run every variant (resumable) and write OUT/sweep.csv; returns the table
    (None with write_table=False, for a caller that tabulates a larger set itself).
    ``specimens_from``: a run folder whose packed specimens the shared packing takes over
    where they are the base case's (shearbox.run.study.adopt_specimens). ``common``: the
    overrides every variant shares (a sweep file's [common]): the shared packing is that
    of the base case with them, so that a common change of the packing is shared too.
    ``patterns``: only the tests whose id matches one of these globs, in every variant
    that has such tests, and only the specimens they need (so that a long sweep can run
    specimen by specimen, its variants side by side, and be cut off with pairs complete)."""
    base_path, out_dir = Path(base_path), Path(out_dir)
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        raise ValueError(f"repeated variant names: {names}")
    if patterns is not None:
        check_patterns(base_path, variants, patterns)
    out_dir.mkdir(parents=True, exist_ok=True)
    shared = None
    if share_packing:
        base = variant_case(base_path, Variant("base", dict(common or {})))
        shared = out_dir / "_specimens"
        pack_case = base
        study.build(pack_case, shared)
        if specimens_from is not None:
            for line in study.adopt_specimens(pack_case, shared, Path(specimens_from)):
                log(line)
        needed = None
        if patterns is not None:
            needed = {t.specimen.specimen_id for v in variants
                      for t in matching_tests(variant_case(base_path, v), patterns)}
        for spec in pack_case.specimens():   # under its lock: sweeps may share the folder
            if needed is None or spec.specimen_id in needed:
                stages.pack(pack_case, spec, shared, progress=False)
    for variant in variants:
        case = variant_case(base_path, variant)
        # every variant is offered the shared specimens: it takes those whose packing deck
        # is its own (study.adopt_specimens compares the decks), so a variant that changes
        # the contact stiffness and scales the pour's back (packing.stiffness_scale) is
        # sheared on the same packed specimens
        run_variant(base_path, variant, out_dir, shared, jobs=jobs, log=log,
                    specimens_from=specimens_from, patterns=patterns)
    if not write_table:
        return None
    table = collect(base_path, variants, out_dir)
    table.to_csv(out_dir / SWEEP_TABLE, index=False)
    return table


def sweep_table(base_path: str | Path, every: list[Variant], chosen: list[Variant],
                out_dir: str | Path, jobs: int = 1, report_only: bool = False,
                specimens_from: str | Path | None = None) -> pd.DataFrame:
    """What a sweep script does: run the chosen variants (unless report_only), then
    tabulate every variant found on disk into OUT/sweep.csv, analysing each once."""
    out_dir = Path(out_dir)
    if not report_only:
        run_sweep(base_path, chosen, out_dir, jobs=jobs, write_table=False,
                  specimens_from=specimens_from)
    table = collect(Path(base_path), every, out_dir)
    table.to_csv(out_dir / SWEEP_TABLE, index=False)
    return table


def variant_script_arguments(doc: str, default_out: str) -> argparse.ArgumentParser:
    """The command line every variant script of bench/ shares: where to write, how many
    jobs, which variants to run, table only, and a run folder to take the packed
    specimen from."""
    ap = argparse.ArgumentParser(description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path(default_out))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="*", help="variant names to run (default: all)")
    ap.add_argument("--report", action="store_true", help="no running: table only")
    ap.add_argument("--specimens-from", type=Path, default=None,
                    help="a run folder whose packed specimen is reused if its packing "
                         "deck matches")
    return ap
