"""Benchmark (not a test): the cost of running a study through SLURM instead of locally.

Runs the same study twice, side by side in one invocation, at the same concurrency:
the local executor (``shearbox run CASE --jobs J --np N``) and the SLURM executor
(``shearbox run CASE --executor slurm --np N``, one job per stage, chained with
afterok) on a single-node cluster with J x N CPUs started here from Debian's slurmctld,
slurmd and munge (tests/executors/testcluster.py; or a running SLURM with --use-cluster).
Both pack the specimen on the rank count the case names (model.packing.np_ranks), and
every run is timed from the command's start until the last
stage is done. Prints each wall time, the LAMMPS time inside it (status.json wall_s),
the ratio SLURM / local (goal: within 1.15) and whether the shear series are
byte-identical. Usage (as root, with the SLURM packages of `make setup`):

    PATH=.venv/bin:$PATH .venv/bin/python bench/slurm_overhead.py [--case cases/quick.toml]
        [--jobs 2] [--np 1] [--first local|slurm] [--workdir DIR] [--use-cluster]
        [--mode sequential|simultaneous] [--distance-m X] [--specimens-from DIR]

--mode simultaneous runs both at once (each with its own slots), for a machine shared
with other work whose load drifts between two sequential runs; --distance-m shortens
the shear (a variant case: stop "distance" at X m); --specimens-from lets both take a
packed specimen instead of packing (then no packing job is timed).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
from pathlib import Path

from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.run import jobs, overview, slurm
# the test suite's cluster: the repository root is on sys.path through the editable install
# of make setup, and tests/ is a namespace package
from tests.executors import testcluster

REPO = Path(__file__).resolve().parents[1]


def shearbox(*args: str) -> list[str]:
    return [sys.executable, "-m", "shearbox.cli", *args]


def lammps_seconds(out: Path, kind: str) -> float:
    """The LAMMPS seconds status.json records for the folder's specimens or tests."""
    return sum(sum(runfolder.read_status(p.parent).wall_s.values())
               for p in out.glob(f"{kind}/*/{runfolder.STATUS_FILE}"))


def toml_text(raw: dict) -> str:
    """A case dict (flat tables of numbers, strings, lists) as TOML."""
    def value(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)
    return "\n".join(f"[{t}]\n" + "".join(f"{k} = {value(v)}\n" for k, v in body.items())
                     for t, body in raw.items())


def variant(case: Path, work: Path, distance_m: float | None) -> Path:
    if distance_m is None:
        return case
    raw = tomllib.loads(case.read_text())
    raw["shear"].update(stop="distance", distance_m=distance_m)
    out = work / f"{case.stem}_short.toml"
    out.write_text(toml_text(raw))
    return out


def adopt(source: Path | None) -> list[str]:
    return ["--specimens-from", str(source)] if source else []


def run_local(case: Path, out: Path, jobs: int, np_ranks: int,
              source: Path | None = None) -> float:
    start = time.monotonic()
    subprocess.run(shearbox("run", str(case), "-o", str(out), "--jobs", str(jobs), "--np",
                            str(np_ranks), "--no-progress",
                            *adopt(source)),
                   check=True, stdout=subprocess.DEVNULL)
    return time.monotonic() - start


def run_slurm(case: Path, out: Path, np_ranks: int, source: Path | None = None,
              poll_s: float = 0.25) -> float:
    start = time.monotonic()
    subprocess.run(shearbox("run", str(case), "-o", str(out), "--executor", "slurm", "--np",
                            str(np_ranks), *adopt(source)),
                   check=True, stdout=subprocess.DEVNULL)
    ids = [e["job_id"] for e in jobs.read_jobs(out)["jobs"].values()]
    while True:   # until every job has ended (a stage is "done" before its job exits)
        rows = overview.stage_rows(out)
        if overview.finished(rows) and not any(i.active for i in slurm.query(ids).values()):
            break
        time.sleep(poll_s)
    wall = time.monotonic() - start
    failed = [r for r in rows if r.state != "done"]
    if failed:
        raise SystemExit(f"SLURM run failed:\n{overview.format_table(rows)}")
    return wall


def same_series(a: Path, b: Path) -> str:
    names = sorted(p.relative_to(a) for p in a.glob("tests/*/shear.csv"))
    equal = sum((a / n).read_bytes() == (b / n).read_bytes() for n in names)
    return f"{equal} of {len(names)}"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", type=Path, default=REPO / "cases" / "quick.toml")
    p.add_argument("--jobs", type=int, default=2, help="local --jobs; the cluster has jobs x np CPUs")
    p.add_argument("--np", type=int, default=1)
    p.add_argument("--first", choices=("local", "slurm"), default="local")
    p.add_argument("--workdir", type=Path, default=None)
    p.add_argument("--mode", choices=("sequential", "simultaneous"), default="sequential")
    p.add_argument("--distance-m", type=float, default=None)
    p.add_argument("--specimens-from", type=Path, default=None, metavar="DIR")
    p.add_argument("--use-cluster", action="store_true",
                   help="submit to the SLURM that $SLURM_CONF / the system names instead of "
                        "starting one")
    a = p.parse_args()
    work = a.workdir or Path(tempfile.mkdtemp(prefix="shearbox-slurm-bench-"))
    for name in ("local", "slurm"):
        if (work / name).exists():
            shutil.rmtree(work / name)
    cluster = None
    if not a.use_cluster:
        reason = testcluster.missing()
        if reason:
            raise SystemExit(reason)
        cluster = testcluster.LocalCluster(work / "cluster", cpus=a.jobs * a.np).start()
    walls = {}
    case_file = variant(a.case.resolve(), work, a.distance_m)
    load_before = os.getloadavg()[0]

    def one(name: str) -> None:
        out = work / name
        walls[name] = (run_local(case_file, out, a.jobs, a.np, a.specimens_from)
                       if name == "local" else run_slurm(case_file, out, a.np, a.specimens_from))
        print(f"{name}: {walls[name]:.1f} s", flush=True)

    try:
        order = ("local", "slurm") if a.first == "local" else ("slurm", "local")
        if a.mode == "sequential":
            for name in order:
                one(name)
        else:
            threads = [threading.Thread(target=one, args=(name,)) for name in order]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            if len(walls) != 2:
                raise SystemExit("a run failed (see above)")
    finally:
        if cluster is not None:
            cluster.stop()
    case = study.load_run_folder(work / "local")
    pack_np = case.model.packing.np_ranks
    n_tests, n_spec = len(case.tests()), len(case.specimens())
    print(f"\n{case_file.name}: {n_spec} specimen(s), {n_tests} test(s); concurrency {a.jobs} x "
          f"{a.np} rank(s) (packing on {pack_np}{', adopted' if a.specimens_from else ''}); "
          f"{a.mode}; {os.cpu_count()} cores; load average {load_before:.1f} before, "
          f"{os.getloadavg()[0]:.1f} after")
    print(f"{'executor':<10}{'wall s':>10}{'LAMMPS s: packing':>19}{'tests':>8}{'jobs':>6}")
    for name in ("local", "slurm"):
        n_jobs = (0 if a.specimens_from else n_spec) + 2 * n_tests if name == "slurm" else "-"
        pack = "adopted" if a.specimens_from else f"{lammps_seconds(work / name, 'specimens'):.1f}"
        print(f"{name:<10}{walls[name]:>10.1f}{pack:>19}"
              f"{lammps_seconds(work / name, 'tests'):>8.1f}{n_jobs:>6}")
    ratio = walls["slurm"] / walls["local"]
    print(f"SLURM / local wall time: {ratio:.3f} (goal <= 1.15: {'met' if ratio <= 1.15 else 'NOT met'})")
    # on a machine shared with other work the engine's own speed drifts between the runs;
    # wall time per slot-second of LAMMPS removes that drift and keeps what the executor adds
    slots = a.jobs * a.np
    lammps = {n: lammps_seconds(work / n, "tests")     # slot-seconds: a packing holds pack_np
              + (0 if a.specimens_from else lammps_seconds(work / n, "specimens") * pack_np)
              for n in walls}
    per = {n: walls[n] / (lammps[n] / slots) for n in walls}
    print(f"wall / (LAMMPS s / {slots} slots): local {per['local']:.3f}, slurm {per['slurm']:.3f}; "
          f"ratio {per['slurm'] / per['local']:.3f} (engine-speed drift removed)")
    print(f"shear.csv byte-identical: {same_series(work / 'local', work / 'slurm')}"
          + ("" if a.np == 1 else " (tests on several ranks may differ)"))
    print(f"run folders: {work}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
