"""Pooling run folders (`shearbox compare DIR... --compare KEY`): per-specimen φ, their
intervals and paired differences across the settings the user names as compared.

Why it refuses: pooled specimens are repeats only if everything but the compared settings
is the same; a folder at another time step, shear length or stiffness would put its
difference into the "specimen spread" or into the compared effect unnoticed. So the
resolved cases (each folder's case.json) are compared key by key, and any difference
outside the compared keys (and the study's identity, :data:`POOLED_FREELY`) refuses the
pool, naming the key and each folder's value.

The statistics are shearbox.reduction.statistics' (one rule each); this module only gathers the
folders' tables and labels each test with its folder's compared settings.
"""

from __future__ import annotations

import itertools
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import pandas as pd

from shearbox.io import rawfiles
from shearbox.storage import runfolder
from shearbox.reduction import analysis, statistics
from shearbox.model.case import flatten
from shearbox.run import study
from shearbox.errors import ShearboxError

#: keys of the resolved case that may differ between pooled folders without being named:
#: what tells the specimens and the tests apart (each test carries its law, size and seed)
#: and what only names or films the study
POOLED_FREELY = ("study.name", "study.description", "study.seeds", "study.sizes",
                 "study.laws", "output.visual_tests", "output.visual_every_m")


#: the compared "setting" that is no case key: the contact law, each test's own (the same
#: specimens sheared under two laws are paired like two velocities)
LAW = "law"


class CompareError(ShearboxError, ValueError):
    """Folders that cannot be pooled: one line per reason."""


def is_named(key: str, names: Sequence[str]) -> bool:
    """Whether a dotted key is one of ``names`` or lies under one (``shear`` names every
    ``shear.*`` key)."""
    return any(key == n or key.startswith(n + ".") for n in names)


def resolved_case(run_dir: Path) -> dict:
    """The folder's resolved case (case.json through shearbox.run.study, with every default
    filled in, so that a folder written with an explicit default equals one without)."""
    return study.load_run_folder(Path(run_dir)).to_dict()


def differences(cases: dict[str, dict], compared: Sequence[str]) -> tuple[list[str], list[str]]:
    """The keys in which the folders differ: (those outside ``compared`` and
    :data:`POOLED_FREELY`, which refuse the pool, as printable lines; the compared keys
    that do differ)."""
    flat = {name: flatten(case) for name, case in cases.items()}
    keys = sorted(set().union(*(f.keys() for f in flat.values())))
    refused, varied = [], []
    for key in keys:
        values = {name: json.dumps(f.get(key), sort_keys=True) for name, f in flat.items()}
        if len(set(values.values())) < 2:
            continue
        if is_named(key, compared):
            varied.append(key)
        elif not is_named(key, POOLED_FREELY):
            refused.append(f"{key}: " + "; ".join(f"{name} = {value}"
                                                   for name, value in values.items()))
    return refused, varied


@dataclass
class Pool:
    """Pooled tests of several folders, each labelled with its folder and the values of
    the compared settings (one column per compared key)."""

    results: pd.DataFrame
    compared: list[str]
    varied: list[str]
    skipped: list[str] = field(default_factory=list)


def pool(run_dirs: Sequence[str | Path], compared: Sequence[str] = (),
         laws: Sequence[str] | None = None,
         settings: analysis.Settings = analysis.Settings()) -> Pool:
    """Analyse each folder (shearbox.reduction.analysis) and stack their tests, after checking that
    the folders differ in nothing but ``compared`` (:func:`differences`). Raises
    CompareError, naming each differing key and its values, otherwise."""
    run_dirs = [Path(d) for d in run_dirs]
    labels = [str(d) for d in run_dirs]
    if len(set(labels)) != len(labels):
        raise CompareError(f"a folder is named twice: {', '.join(labels)}")
    cases = {label: resolved_case(d) for label, d in zip(labels, run_dirs)}
    known = set().union(*(flatten(c).keys() for c in cases.values()))
    for key in compared:
        if key == LAW:
            continue
        if not any(is_named(k, [key]) for k in known):
            raise CompareError(f"--compare {key}: no such setting in the folders' case.json "
                               "(a dotted key such as shear.velocity_m_s or time.dt_s)")
    refused, varied = differences(cases, [k for k in compared if k != LAW])
    if refused:
        raise CompareError("the folders differ in more than the compared settings ("
                           + (", ".join(compared) or "none named") + "): "
                           + " | ".join(refused)
                           + " (name a key with --compare to compare it)")
    _same_specimens(run_dirs)
    frames, skipped = [], []
    for label, run_dir in zip(labels, run_dirs):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = analysis.analyze_run(run_dir, settings)
        skipped += found.skipped
        flat = flatten(cases[label])
        frame = found.results.assign(run=label)
        for key in compared:
            if key == LAW:
                continue          # each test carries its own law
            values = {k: v for k, v in flat.items() if is_named(k, [key])}
            frame[key] = (json.dumps(next(iter(values.values())))
                          if len(values) == 1 else json.dumps(values, sort_keys=True)) \
                if values else "null"
        frames.append(frame)
    results = pd.concat(frames, ignore_index=True)
    if laws:
        results = results[results["law"].isin(laws)].reset_index(drop=True)
    key = ["law", "n_particles", "seed", "sigma_kpa", *compared]
    twice = results[results.duplicated(key, keep=False)]
    if len(twice):
        raise CompareError("the same test (law, size, seed, load"
                           + (", " + ", ".join(compared) if compared else "")
                           + ") is in more than one folder: "
                           + ", ".join(sorted(set(twice["test_id"] + " in " + twice["run"]))))
    return Pool(results=results, compared=list(compared), varied=varied, skipped=skipped)


def _same_specimens(run_dirs: Sequence[Path]) -> None:
    """Refuse to pair specimens of one id that were packed on different MPI rank counts:
    another domain decomposition pours another packing, so they are not the same specimen
    (a paired difference between them would be a difference between specimens)."""
    packed: dict[str, dict[str, int | None]] = {}
    for run_dir in run_dirs:
        for folder in sorted(runfolder.specimens_dir(run_dir).glob("*")):
            if (folder / rawfiles.PACKED_DATA).is_file():
                packed.setdefault(folder.name, {})[str(run_dir)] = runfolder.packed_ranks(folder)
    for specimen, ranks in packed.items():
        if len(set(ranks.values())) > 1:
            shown = ", ".join(f"{r or 'unknown'} in {d}" for d, r in ranks.items())
            raise CompareError(f"specimen {specimen} was packed on different MPI rank counts "
                               f"({shown}): not the same specimen, so not paired")


def setting_label(pooled: Pool) -> pd.Series:
    """One label per test for the combination of its compared settings."""
    if not pooled.compared:
        return pd.Series("", index=pooled.results.index)
    return pooled.results[pooled.compared].astype(str).apply(
        lambda r: ", ".join(f"{k}={v}" for k, v in r.items()), axis=1)


@dataclass
class Comparison:
    specimens: pd.DataFrame       # one row per specimen and setting: phi
    intervals: pd.DataFrame       # per law, size and setting: mean, sd, t-interval
    pairs: pd.DataFrame           # per law, size and two settings: the paired difference
    left_out: list[str]


def compare(pooled: Pool, value: str = "tau_f_kpa", admit: str = "critical_state",
            level: float = 0.95, margin: float = statistics.MARGIN_SETTINGS_DEG) -> Comparison:
    """Per-specimen φ under each combination of the compared settings (the one rule of
    statistics.specimen_phis, with the loads taken over every setting of a law and size,
    so that each φ rests on the same loads), their intervals, and for every two settings
    the paired difference over the specimens seen at both."""
    results = pooled.results.assign(setting=setting_label(pooled))
    # the law is a group unless it is what is compared; then it is part of the setting
    group = ["n_particles"] if LAW in pooled.compared else ["law", "n_particles"]
    by = group + ["setting"]
    loads_by = by if is_named("study.normal_stresses_pa", pooled.compared) else group
    phis, left_out = statistics.specimen_phis(results, by=by, value=value, admit=admit,
                                              loads_by=loads_by)
    intervals = statistics.specimen_intervals(phis, by=by, level=level)
    pair_tables = []
    for a, b in itertools.combinations(sorted(phis["setting"].unique()), 2):
        _, table = statistics.paired_specimens(phis, "setting", a, b, by=group, level=level,
                                               margin=margin)
        pair_tables.append(table)
    pairs = pd.concat(pair_tables, ignore_index=True) if pair_tables else pd.DataFrame()
    if LAW in pooled.compared:            # the tables keep a law column: "compared"
        for frame in (phis, intervals, pairs):
            if len(frame.columns):
                frame.insert(0, "law", "compared")
    return Comparison(specimens=phis, intervals=intervals, pairs=pairs, left_out=left_out)


def rate_fits(comparison: Comparison, protocol_mm_s: float, target_mm_s: float,
              tolerance_deg: float = 0.5, level: float = 0.95) -> pd.DataFrame:
    """When the velocity alone is compared: statistics.rate_fits per law and size on the
    per-specimen φ (settings ``shear.velocity_m_s=V``, V in m/s)."""
    rows = []
    phis = comparison.specimens
    key = "shear.velocity_m_s="
    if not len(phis) or not phis["setting"].str.fullmatch(key + r"[^,]+").all():
        return pd.DataFrame()
    phis = phis.assign(velocity_mm_s=1e3 * phis["setting"].str[len(key):].astype(float))
    for (law, n), group in phis.groupby(["law", "n_particles"], sort=True):
        fits = statistics.rate_fits(group, protocol_mm_s, target_mm_s,
                                    tolerance_deg=tolerance_deg, level=level)
        if len(fits):
            fits.insert(0, "n_particles", n)
            fits.insert(0, "law", law)
            rows.append(fits)
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()
