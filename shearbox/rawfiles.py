"""The names of a test folder's raw outputs and the columns of its raw records: what the
decks write (shearbox.deck, shearbox.engines) and what the run-folder layer, the shear
stage and the diagnostics read, in one place below all of them."""

from __future__ import annotations

#: the columns of the fix print records (shear.raw, compact.raw), in the order written
RAW_COLUMNS = ("step", "time_s", "disp_m", "fx_box_n", "fx_upper_n", "fy_plate_n",
               "fy_bottom_n", "plate_y_m", "ke_j", "contacts", "sliding_fraction")

#: the shear's stability windows (compute pair/local dumps; shearbox.diagnostics)
DIAG_FILE = "diag.local"
#: diagnostics windows per shear stage, and consecutive steps per window (chatter needs
#: at least 3)
WINDOWS = 4
WINDOW_STEPS = 4

#: the contact-force dumps of each stage where the engine writes them (LIGGGHTS: the
#: sliding share is counted from them, shearbox.dumps.sliding_shares)
CONTACT_DUMPS = {"compact": "contacts_compact.local", "shear": "contacts_shear.local"}

#: what one shear segment writes afresh -> the test's file that the shear stage appends it
#: to once the segment has finished (so that a killed segment leaves nothing half-appended)
SEGMENT_FILES = {"shear.raw": "shear.segment.raw",
                 DIAG_FILE: "diag.segment.local",
                 CONTACT_DUMPS["shear"]: "contacts_shear.segment.local"}
#: the restart a segment ends with (renamed to shear.restart.<step> once it has finished)
SEGMENT_RESTART = "shear.restart.part"
