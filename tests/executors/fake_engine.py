#!/usr/bin/env python3
"""A stand-in for lmp_shearbox in the executor tests: it 'runs' a packing deck in a second
(the halt line, 'Total wall time' and packed.data.part, which is all shearbox.run.study reads
of it; with $FAKE_ENGINE_RELEASE, not before that file exists), and appends one line per run to $FAKE_ENGINE_RUNS so the tests count the runs."""
import os
import sys
import time

args = sys.argv[1:]
if "-h" in args or not args:
    print("fake engine")
    sys.exit(0)
deck = args[args.index("-in") + 1]
log = args[args.index("-log") + 1]
with open(os.environ["FAKE_ENGINE_RUNS"], "a") as fh:
    fh.write(f"{os.getcwd()} {deck} {os.getpid()}\n")
time.sleep(float(os.environ.get("FAKE_ENGINE_SECONDS", "1")))
# a run that lasts until the test lets it end (the file $FAKE_ENGINE_RELEASE appears)
release = os.environ.get("FAKE_ENGINE_RELEASE")
deadline = time.monotonic() + 120
while release and not os.path.exists(release) and time.monotonic() < deadline:
    time.sleep(0.05)
if os.environ.get("FAKE_ENGINE_FAIL"):
    with open(log, "w") as fh:
        fh.write("ERROR: fake failure for the test\n")
    sys.exit(1)
if deck == "in.pack":
    with open("packed.data.part", "w") as fh:
        fh.write("fake packed state\n")
with open(log, "w") as fh:
    fh.write("Fix halt condition for fix-id settled met on step 100\nTotal wall time: 0:00:01\n")
