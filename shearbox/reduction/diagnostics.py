"""Every shear run's stability diagnostics: the reduction of a test folder to
``diagnostics.json`` (the checks are shearbox.reduction.stability; the deck lines that record them
are templates/diagnostics.lmp.j2, their numbers from shearbox.run.deck.diagnostics_context).

During the shear stage LAMMPS writes ``diag.local`` (``dump local``): at ``rawfiles.WINDOWS``
evenly spaced points of the shear, ``rawfiles.WINDOW_STEPS`` consecutive steps of every
neighbour pair: the two atom ids, the centre distance and the tangential force on i
(``compute pair/local``). For ``gran/distance`` (spring, distance, spring_literal) that
force is its p2, the signed f_s on i in the paper's frame; for ``pair granular``
(spring_builtin, hertz_mindlin) it is the vector (p1, p2) with x_i - x_j = (p10, p11), turned into the
signed scalar by :func:`shearbox.reduction.stability.signed_tangential_force`. The file stays
small (16 frames of ~1000-5000 pairs).

From it (read by shearbox.storage.readers.read_stability_files), the shear series and the status,
:func:`diagnose` computes

- the chatter share (stability.chatter_share per window; the largest is reported);
- the largest overlap as a share of the smaller diameter, over the windows;
- the energy ratio of the grains' kinetic energy (shear.csv) to that of the specimen
  moving at the drive speed, or to the at-rest level of the compaction criterion
  (:func:`rest_energy`) where that is larger: sustained (median over the last quarter of the shear; the
  verdict uses this one) and peak (the largest sample; slip events in a small specimen
  reach a few hundred without anything being wrong, so it is reported, not judged);
- lost atoms and blow-ups (from the run's status);
- creep under load: the plate's sinking speed over the end of the compaction
  (compact.csv); for a law with static friction whose compaction did not settle, a speed
  above the compaction criterion's plate speed (its case's compaction.plate_speed_m_s,
  CREEP_LIMIT_M_S for a lone folder) fails the run (a loaded specimen of such a law must stop; at full
  size and dt ratio 0.8 the spring law's did not);

and returns them with the verdict (:func:`shearbox.reduction.stability.assess`), which the shear
stage (shearbox.run.shear_stage) and :func:`diagnose_folder` write to ``diagnostics.json`` in
the test folder.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox.io import rawfiles
from shearbox.physics import laws, particles
from shearbox.model import cost
from shearbox.storage import readers, runfolder
from shearbox.reduction import stability


#: the columns shearbox analyze carries into results.csv
RESULT_FIELDS = ("dt_ratio", "chatter_share", "max_overlap_share", "energy_ratio",
                 "energy_ratio_peak", "compaction_settled", "compaction_creep_mm_s",
                 "lost_atoms", "stable", "warnings", "diagnostic_notes")

#: plate speed at the end of compaction above which the specimen of a law with static
#: friction (its record, shearbox.physics.laws: a loaded specimen must stop) is said to creep: the
#: compaction criterion's default plate speed (compaction.plate_speed_m_s)
CREEP_LIMIT_M_S = 1e-4
#: the end of the compaction over which the plate speed is fitted
CREEP_WINDOW_S = 0.005
#: raised whenever a check or its rule changes: a diagnostics.json of another version is
#: recomputed by result_columns (the run's own files hold everything it needs)
DIAGNOSTICS_VERSION = 3

# --------------------------------------------------------------------------- reading
def pair_table(frame: pd.DataFrame, law: str) -> pd.DataFrame:
    """id_i, id_j, dist and the signed tangential force fs of one dump frame."""
    out = pd.DataFrame({"id_i": frame["c_diag_ids[1]"].astype(int).to_numpy(),
                        "id_j": frame["c_diag_ids[2]"].astype(int).to_numpy(),
                        "dist": frame["c_diag_pair[1]"].to_numpy()})
    if laws.law(law).gran_distance:
        out["fs"] = frame["c_diag_pair[2]"].to_numpy()
    else:
        vec = pd.DataFrame({"fs_x": frame["c_diag_pair[2]"].to_numpy(),
                            "fs_y": frame["c_diag_pair[3]"].to_numpy(),
                            "dx": frame["c_diag_pair[4]"].to_numpy(),
                            "dy": frame["c_diag_pair[5]"].to_numpy()})
        # pairs not in contact: single() leaves every extra at 0 (no frame, no force)
        touching = np.hypot(vec["dx"].to_numpy(), vec["dy"].to_numpy()) > 0
        fs = np.zeros(len(vec))
        if touching.any():
            fs[touching] = stability.signed_tangential_force(vec[touching])
        out["fs"] = fs
    return out


def consecutive_windows(steps: list[int]) -> list[list[int]]:
    """Indices of runs of consecutive steps (step k+1 follows step k)."""
    groups: list[list[int]] = []
    for index, step in enumerate(steps):
        if groups and step == steps[groups[-1][-1]] + 1:
            groups[-1].append(index)
        else:
            groups.append([index])
    return groups


def dt_ratio(meta: dict) -> float:
    """dt / sqrt(m_min / kn) of a test (test.json keys): :func:`shearbox.model.cost.record_dt_ratio`,
    the one place it is computed."""
    return cost.record_dt_ratio(meta)


def specimen_mass(meta: dict) -> float:
    """Total grain mass of the uniform diameter distribution [kg]."""
    a, b = float(meta["d_min_m"]), float(meta["d_max_m"])
    return (int(meta["n_particles"]) * float(meta["grain_density_kg_m3"])
            * float(meta["thickness_m"]) * math.pi * particles.mean_squared_diameter(a, b) / 4)


#: a packing counts as at rest with KE below this x N m50 g d50: the compaction
#: criterion's default (compaction.ke_ratio), for a folder whose case does not say
REST_KE_RATIO = 1e-3
#: g of a test record written before the record carried gravity_m_s2 (the case default)
DEFAULT_GRAVITY_M_S2 = 9.81


def rest_energy(meta: dict, ke_ratio: float = REST_KE_RATIO) -> float:
    """ke_ratio x N m50 g d50 [J], m50 the mass of a d50 disc and g the test's own gravity
    (the record's gravity_m_s2), so that the level is the one its compaction was held to."""
    d50 = float(meta.get("d50_m", 0.5 * (float(meta["d_min_m"]) + float(meta["d_max_m"]))))
    m50 = float(meta["grain_density_kg_m3"]) * float(meta["thickness_m"]) * math.pi * d50**2 / 4
    gravity = meta.get("gravity_m_s2")
    gravity = DEFAULT_GRAVITY_M_S2 if gravity is None else float(gravity)
    return ke_ratio * int(meta["n_particles"]) * m50 * gravity * d50


def diagnose_frames(frames: list[tuple[int, pd.DataFrame]], law: str,
                    radii: dict[int, float] | None) -> dict:
    """Chatter per window and the largest overlap share, from dump frames."""
    tables = [(step, pair_table(frame, law)) for step, frame in frames]
    steps = [s for s, _ in tables]
    chatter = []
    # the first rawfiles.WINDOWS windows (decks before the last-window stop wrote one more at the end)
    for group in consecutive_windows(steps)[:rawfiles.WINDOWS]:
        if len(group) < 3:
            continue
        window = [tables[k][1] for k in group]
        scale = max(float(np.max(np.abs(t["fs"]))) if len(t) else 0.0 for t in window)
        share = stability.chatter_share(window, min_force=1e-9 * scale)
        chatter.append({"first_step": steps[group[0]], "steps": len(group), "share": share})
    overlap = math.nan
    if radii is not None and tables:
        best = 0.0
        for _, t in tables:
            if not len(t):
                continue
            ri = t["id_i"].map(radii).to_numpy(float)
            rj = t["id_j"].map(radii).to_numpy(float)
            ok = np.isfinite(ri) & np.isfinite(rj)
            shares = stability.overlap_shares(t["dist"].to_numpy()[ok], ri[ok], rj[ok])
            if len(shares):
                best = max(best, float(np.max(shares)))
        overlap = best
    finite = [c["share"] for c in chatter if math.isfinite(c["share"])]
    return {"chatter_share": max(finite) if finite else math.nan, "chatter_windows": chatter,
            "max_overlap_share": overlap}


def compaction_creep(series: pd.DataFrame | None, window_s: float = CREEP_WINDOW_S) -> float:
    """Sinking speed of the plate (m/s, > 0 downwards) over the last ``window_s`` of the
    compaction (compact.csv as read, shearbox.storage.readers.read_stability_files): the
    least-squares slope of plate_y against time. NaN without the series or enough rows."""
    if series is None:
        return math.nan
    if not {"time_s", "plate_y_m"} <= set(series.columns) or len(series) < 3:
        return math.nan
    t = pd.to_numeric(series["time_s"], errors="coerce").to_numpy(float)
    y = pd.to_numeric(series["plate_y_m"], errors="coerce").to_numpy(float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    tail = t >= t[-1] - window_s if len(t) else t
    if tail.sum() < 3 or np.ptp(t[tail]) <= 0:
        return math.nan
    return -float(np.polyfit(t[tail], y[tail], 1)[0])


def diagnose_folder(folder: str | Path, write: bool = True) -> dict:
    """The diagnostics of one test folder (see the module docstring); written to
    diagnostics.json unless ``write`` is False."""
    folder = Path(folder)
    meta = runfolder.read_test(folder).as_dict()
    status = runfolder.read_status(folder)
    out = diagnose(meta, status,
                   runfolder.compaction_criteria(folder), runfolder.engine_of_test(folder),
                   readers.read_stability_files(folder, status))
    if write and (out["shear_stage"] in ("done", "failed") or status.failed_stages()):
        runfolder.write_diagnostics(folder, out)
    return out


def diagnose(meta: dict, status: runfolder.Status, criteria: dict, engine: str,
             files: readers.StabilityFiles) -> dict:
    """The diagnostics of one test from what was read of its folder: its record (test.json's
    keys), its status, the compaction criterion its case held it to
    (runfolder.compaction_criteria: the defaults where empty), its engine and its files."""
    ke_ratio = float(criteria.get("ke_ratio", REST_KE_RATIO))
    creep_limit = float(criteria.get("plate_speed_m_s", CREEP_LIMIT_M_S))
    law = meta["law"]
    frames = files.frames
    result = diagnose_frames(frames, law, files.radii)
    energy = energy_peak = math.nan
    series = files.shear
    if series is not None:
        if "ke_j" in series.columns and len(series):
            ke = pd.to_numeric(series["ke_j"], errors="coerce").to_numpy(float)
            energy_peak = stability.energy_ratio(ke, specimen_mass(meta),
                                                   float(meta["velocity_m_s"]))
            energy = stability.sustained_energy_ratio(ke, specimen_mass(meta),
                                                        float(meta["velocity_m_s"]),
                                                        floor_j=rest_energy(meta, ke_ratio))
    error = status.error_text()   # "<stage>: <message>", as the warning has always quoted it
    shear_state = status.state("shear").value
    lost = status.lost_atoms
    verdict = stability.assess(max_overlap_share=result["max_overlap_share"],
                                 chatter=result["chatter_share"], energy=energy, lost_atoms=lost)
    warnings_ = list(verdict.warnings)
    failed = status.failed_stages()
    # a stage stopped from outside (Ctrl-C, SIGTERM, a cancelled job) says nothing of the
    # method: it is not judged, as a test not yet run is not (stable needs a finished shear)
    interrupted = status.error is not None and status.error.kind is runfolder.ErrorKind.interrupted
    if failed and not lost and not interrupted:
        first = error.splitlines()[0] if error else ""
        warnings_.append(f"{failed[0]} failed: {first}" if first else f"{failed[0]} failed")
    compacted = status.state("compact") == runfolder.StageState.done
    settled = compacted and status.compaction_settled is not False
    # a compaction that failed (lost atoms, interrupted) has no end state to judge
    creep = compaction_creep(files.compact) if compacted else math.nan
    static_friction = laws.law(law).static_friction
    if (static_friction and not settled and math.isfinite(creep)
            and abs(creep) > creep_limit):
        warnings_.append(
            f"creep under load: the plate still moved at {1e3 * creep:+.2f} mm/s (downwards > 0) "
            f"at the end of the compaction, {abs(creep) / float(meta['velocity_m_s']):.0%} of the "
            f"shear velocity; {law} has static friction, so its specimen should stop: the time "
            "step is too large for this specimen (docs/stability.md)")
    creep_note = None
    if (not static_friction and not settled and math.isfinite(creep)
            and abs(creep) > creep_limit):
        creep_note = (f"creep under load: the plate still moved at {1e3 * creep:+.2f} mm/s at "
                      f"the end of the compaction ({abs(creep) / float(meta['velocity_m_s']):.0%} "
                      f"of the shear velocity); {law} has no static friction, so this is the "
                      "law's own creep, not judged (docs/distance_law.md)")
    ratio = dt_ratio(meta)
    # the stability map's limit (the law's record): a run above it is warned about even
    # if its own checks pass (its windows may have missed the failure)
    limit = laws.law(law).stable_ratio((meta.get("contact") or {}).get("normal_reading", "linear"),
                                       engine)
    # 1 % slack: the map's time steps are rounded (7.3e-7 s is ratio 0.80006)
    if limit is not None and math.isfinite(ratio) and ratio > 1.01 * limit:
        warnings_.append(f"time step: dt/sqrt(m_min/kn) = {ratio:.2f} is beyond {limit:g}, the "
                         f"largest at which {law} passed every check in docs/stability.md")
    # a check that could not be made is a note, not a failure: "stable" judges only what
    # was measured (a run from before the diagnostics window existed has no diag file)
    notes = []
    if not frames and shear_state == "done":
        notes.append(f"no {rawfiles.DIAG_FILE}: chatter and overlap not measured")
    if creep_note:
        notes.append(creep_note)
    if failed and interrupted:
        notes.append(f"{failed[0]} stopped from outside: not judged until it has run")
    out = {
        "version": DIAGNOSTICS_VERSION,
        "test_id": meta["test_id"], "law": law, "dt_ratio": ratio,
        "shear_stage": shear_state, "chatter_share": result["chatter_share"],
        "chatter_windows": result["chatter_windows"],
        "max_overlap_share": result["max_overlap_share"], "energy_ratio": energy,
        "energy_ratio_peak": energy_peak,
        "lost_atoms": lost,
        # judged only for laws with static friction (above): the distance law creeps
        # under load at any dt, so its compaction does not meet the criterion either way
        "compaction_settled": settled,
        "compaction_creep_mm_s": 1e3 * creep,
        "stable": (not warnings_) and shear_state == "done",
        "warnings": warnings_,
        "notes": notes,
        "limits": {"overlap_share": stability.OVERLAP_LIMIT_SHARE,
                   "chatter_share": stability.CHATTER_LIMIT_SHARE,
                   "energy_ratio": stability.ENERGY_GROWTH_LIMIT},
    }
    return out


def stability_verdicts(results: pd.DataFrame) -> pd.Series:
    """Each test's stability as a verdict (results: one row per test, with the columns
    ``stable`` and ``warnings`` of result_columns): False where the diagnostics found
    something (a warning: a blow-up, lost atoms, chatter, a failed stage), True where the
    test is stable, and None (no verdict) while a test without a finding has not run to
    its end (queued, running, or stopped from outside: a scheduling fact, not one of the
    method)."""
    if "stable" not in results.columns:
        return pd.Series([None] * len(results), index=results.index, dtype=object)
    stable = results["stable"].fillna(False).astype(bool)
    found = (results["warnings"].fillna("").astype(str) != "" if "warnings" in results.columns
             else pd.Series(False, index=results.index))
    verdicts = pd.Series([None] * len(results), index=results.index, dtype=object)
    verdicts[stable & ~found] = True
    verdicts[found] = False
    return verdicts


def combined_verdict(verdicts: pd.Series) -> bool | None:
    """One verdict for several (stability_verdicts' True, False or None, a variant's tests
    or a setting's variants): False when any is, None while any has none, else True."""
    if verdicts.eq(False).any():
        return False
    if verdicts.isna().any():
        return None
    return True


def result_columns(folder: str | Path) -> dict:
    """The RESULT_FIELDS of one test for results.csv: diagnostics.json when it is newer
    than the shear output, else computed now (and written)."""
    folder = Path(folder)
    path = folder / runfolder.DIAGNOSTICS_FILE
    sources = [folder / n for n in (*rawfiles.SERIES_FILES.values(), rawfiles.DIAG_FILE,
                                    runfolder.STATUS_FILE)
               if (folder / n).exists()]
    try:
        fresh = path.exists() and all(path.stat().st_mtime >= s.stat().st_mtime for s in sources)
        try:
            found = runfolder.read_diagnostics(folder) if fresh else None
        except runfolder.RunFolderError:
            found = None            # written under other rules: computed again below
        data = found.as_dict() if found is not None else None
        if data is None or data.get("version") != DIAGNOSTICS_VERSION:
            data = diagnose_folder(folder)   # stale, or written under other rules
    except (FileNotFoundError, KeyError, ValueError) as error:
        data = {"warnings": [f"diagnostics unavailable: {error}"], "stable": False}
    row = {name: data.get(name, math.nan) for name in RESULT_FIELDS}
    row["warnings"] = "; ".join(data.get("warnings") or [])
    row["diagnostic_notes"] = "; ".join(data.get("notes") or [])
    row["stable"] = bool(data.get("stable", False))
    row["lost_atoms"] = bool(data.get("lost_atoms", False))
    row["compaction_settled"] = bool(data.get("compaction_settled", False))
    return row
