"""The names of what a specimen's and a test's folder hold and the columns of the raw
records: the decks and their logs, the data files and restarts, the raw records and the
tidy series made from them, the dumps. What the decks write (shearbox.run.deck,
shearbox.engines) and what the run-folder layer, the stages, the diagnostics and the
figures read, in one place below all of them; the run folder around those folders
(DIR/specimens/<id>/, DIR/tests/<id>/, the records, the analysis' tables and figures) is
shearbox.storage.runfolder's."""

from __future__ import annotations

#: the columns of the fix print records (shear.raw, compact.raw), in the order written
RAW_COLUMNS = ("step", "time_s", "disp_m", "fx_box_n", "fx_upper_n", "fy_plate_n",
               "fy_bottom_n", "plate_y_m", "ke_j", "contacts", "sliding_fraction")

#: each stage's deck and the engine's log of it (the pack's in the specimen's folder, the
#: compaction's and the shear's in the test's)
DECKS = {"pack": "in.pack", "compact": "in.compact", "shear": "in.shear"}
LOGS = {"pack": "log.pack", "compact": "log.compact", "shear": "log.shear"}

#: a specimen's random cloud (the pour's input) and its packed state
INITIAL_DATA = "initial.data"
PACKED_DATA = "packed.data"
#: a test's box built around the packed specimen (the compaction's input), the compacted
#: state and its restart with the contact history (the shear's input), the sheared state
ASSEMBLED_DATA = "assembled.data"
COMPACTED_DATA = "compacted.data"
COMPACTED_RESTART = "compacted.restart"
SHEARED_DATA = "sheared.data"

#: a test stage's fix print record, and the tidy series the run-folder layer makes of it
RAW_FILES = {"compact": "compact.raw", "shear": "shear.raw"}
SERIES_FILES = {"compact": "compact.csv", "shear": "shear.csv"}

#: what a stage writes under a name of its own and renames once it has finished, so that a
#: file cut short by a killed run never looks finished
PART_SUFFIX = ".part"


def part(name: str) -> str:
    """The name a stage writes ``name`` under until it has finished."""
    return name + PART_SUFFIX


#: the restart each finished segment of a shear ends with (by its last step)
SHEAR_RESTART = "shear.restart.{step}"


def shear_restart(step: int | str) -> str:
    return SHEAR_RESTART.format(step=step)


#: the shear's stability windows (compute pair/local dumps; shearbox.reduction.diagnostics)
DIAG_FILE = "diag.local"
#: diagnostics windows per shear stage, and consecutive steps per window (chatter needs
#: at least 3)
WINDOWS = 4
WINDOW_STEPS = 4

#: the contact-force dumps of each stage where the engine writes them (LIGGGHTS: the
#: sliding share is counted from them, shearbox.io.dumps.sliding_shares)
CONTACT_DUMPS = {"compact": "contacts_compact.local", "shear": "contacts_shear.local"}

#: what one shear segment writes afresh -> the test's file that the shear stage appends it
#: to once the segment has finished (so that a killed segment leaves nothing half-appended)
SEGMENT_FILES = {RAW_FILES["shear"]: "shear.segment.raw",
                 DIAG_FILE: "diag.segment.local",
                 CONTACT_DUMPS["shear"]: "contacts_shear.segment.local"}
#: the restart a segment ends with (renamed to shear.restart.<step> once it has finished)
SEGMENT_RESTART = "shear.restart.part"

#: the shear's snapshots, where the case asks for them (output.snapshots), one dump a frame
SNAPSHOTS_DIR = "snapshots"
SNAPSHOT_DUMPS = "shear.*.dump"
#: the visual frames of the tests the case names in output.visual_tests (shearbox.output.visual)
VISUAL_DIR = "visual"
VISUAL_ATOMS = "atoms.{step}.dump"
VISUAL_CONTACTS = "contacts.{step}.dump"
