"""Benchmark (not a test): the speed of each contact law on one settled 2D specimen.

Settles ~1500 discs (2-4 mm, 1 cm thick, quartz: density/disc 26.5 kg/m^2) on a floor of
fixed wall discs in a box periodic in x, then runs the same steps from the same state with
each law and prints million atom-steps per second and the ratio to the fastest built-in
granular style, and the side-by-side ratios of the spring law (gran/distance's incremental
spring) to gran/hooke/history and to spring_builtin (pair granular's hooke +
linear_history). Usage:

    python bench/bench_laws.py [--steps 20000] [--np 1 2] [--workdir DIR]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from shearbox.physics import laws
from shearbox.storage import readers
from shearbox.physics.laws import ContactSpec, pair_commands
from shearbox.engines.lammps import LAMMPS

KN, KS, MU, H = 1.0e8, 2.5e7, 0.51, 0.215
RHO_T = 26.5          # kg/m^2: 2650 kg/m^3 x 1 cm
D_MIN, D_MAX = 2e-3, 4e-3
DT = 5e-7             # s; 0.55 sqrt(m_min / kn): well inside the linear stability limit
WIDTH = 0.2
COLUMNS, ROWS = 50, 30


def specimen_data(path: Path, seed: int = 1) -> int:
    rng = np.random.default_rng(seed)
    pitch = WIDTH / COLUMNS  # 4 mm: no initial overlap
    lines = []
    k = 0
    for row in range(ROWS):
        for col in range(COLUMNS):
            k += 1
            d = rng.uniform(D_MIN, D_MAX)
            x = -WIDTH / 2 + (col + 0.5) * pitch
            y = (row + 1.0) * pitch
            lines.append(f"{k} 1 {d!r} 1000.0 {x!r} {y!r} 0.0")
    # floor: touching wall discs of 2 mm along y = 0
    nwall = int(round(WIDTH / D_MIN))
    for col in range(nwall):
        k += 1
        x = -WIDTH / 2 + (col + 0.5) * D_MIN
        lines.append(f"{k} 2 {D_MIN!r} 1000.0 {x!r} 0.0 0.0")
    top = (ROWS + 2) * pitch
    head = ["bench specimen", "", f"{k} atoms", "2 atom types", "",
            f"{-WIDTH / 2!r} {WIDTH / 2!r} xlo xhi", f"{-D_MIN!r} {top!r} ylo yhi",
            "-0.001 0.001 zlo zhi", "", "Atoms # sphere", ""]
    path.write_text("\n".join(head + lines) + "\n")
    return k


COMMON = """units si
dimension 2
atom_style sphere
boundary p f p
newton {newton}
comm_modify vel yes
read_data {data}
set type 1 density/disc 26.5
# wall discs: very heavy (m_eff = grain mass) and never integrated
set type 2 density/disc 2.65e7
group grains type 1
group wall type 2
neighbor 0.0004 bin
neigh_modify delay 0 every 1 check yes exclude type 2 2
"""


def settle_deck(data_in: str, data_out: str) -> str:
    # the specimen of the earlier figures: pair granular's spring
    spec = ContactSpec("spring_builtin", KN, KS, MU, 0.5, 0.5, 2 * D_MAX)
    return COMMON.format(newton="on", data=data_in) + "\n".join(
        pair_commands(spec)
        + ["fix 1 grains nve/sphere disc", "fix 2 all enforce2d",
           # 10 g to fill the gaps of the starting grid quickly, then 1 g to rest
           "fix 3 grains gravity 98.1 vector 0 -1 0",
           "thermo_style custom step ke", "thermo 10000",
           f"timestep {DT!r}", "run 80000",
           "unfix 3", "fix 3 grains gravity 9.81 vector 0 -1 0",
           "velocity grains set 0 0 0", "run 40000",
           f"write_data {data_out}"]) + "\n"


def law_lines(name: str) -> list[str]:
    cut = 2 * D_MAX
    if name == "gran/hooke":
        # history-free built-in; gamma_n = 2 h sqrt(kn / m_eff) for two median grains
        m_med = RHO_T * math.pi * (1.5e-3) ** 2 / 2
        g = 2 * H * math.sqrt(KN / m_med)
        return ["comm_modify vel yes", f"pair_style gran/hooke {KN!r} {KS!r} {g!r} {g!r} {MU!r} 1",
                "pair_coeff * *"]
    if name == "gran/hooke/history":
        m_med = RHO_T * math.pi * (1.5e-3) ** 2 / 2
        g = 2 * H * math.sqrt(KN / m_med)
        return ["comm_modify vel yes",
                f"pair_style gran/hooke/history {KN!r} {KS!r} {g!r} {g!r} {MU!r} 1",
                "pair_coeff * *"]
    law, _, mass = name.partition(":")
    kw = {"mass": mass} if mass else {}
    takes = laws.law(law).takes
    if takes("wall_group") and mass == "neighbor":
        kw["wall_group"] = "wall"     # walls count as the grain's own mass in eq. (7)
    if takes("hertz_working_force_n"):
        kw.update(hertz_working_force_n=10.0, hertz_reference_radius_m=1.5e-3)
    return pair_commands(ContactSpec(law, KN, KS, MU, H, H, cut, **kw))


LAWS = ["gran/hooke", "gran/hooke/history", "spring", "spring_builtin", "hertz_mindlin",
        "distance:neighbor", "distance:reduced", "spring_literal"]
BUILTIN = ["gran/hooke", "gran/hooke/history", "spring_builtin", "hertz_mindlin"]
#: (law, reference) pairs whose ratio is printed side by side
PAIRS = [("spring", "gran/hooke/history"), ("spring", "spring_builtin"),
         ("distance:neighbor", "gran/hooke")]


def run_deck(engine: Path, folder: Path, name: str, deck: str, nprocs: int) -> str:
    (folder / f"in.{name}").write_text(deck)
    cmd = [str(engine), "-in", f"in.{name}", "-log", f"log.{name}", "-screen", "none"]
    if nprocs > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs)] + cmd
    subprocess.run(cmd, cwd=folder, check=True)
    log = (folder / f"log.{name}").read_text()
    if "ERROR" in log:
        raise RuntimeError(f"{name} failed:\n{log[-2000:]}")
    return log


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--np", type=int, nargs="+", default=[1], dest="nprocs")
    ap.add_argument("--repeat", type=int, default=1, help="runs per law; the best is kept")
    ap.add_argument("--workdir", type=Path, default=None)
    args = ap.parse_args(argv)
    engine = LAMMPS.executable()
    folder = args.workdir or Path(tempfile.mkdtemp(prefix="bench_laws_"))
    folder.mkdir(parents=True, exist_ok=True)
    natoms = specimen_data(folder / "start.data")
    print(f"engine {engine}\nfolder {folder}\nsettling {natoms} atoms ...", flush=True)
    run_deck(engine, folder, "settle", settle_deck("start.data", "settled.data"), 1)

    # round-robin over the laws, best of --repeat: a shared machine's noise then hits
    # every law alike
    results: dict[tuple[str, int], float] = {}
    for rep in range(args.repeat):
        for nprocs in args.nprocs:
            for law in LAWS:
                deck = COMMON.format(newton="off" if nprocs > 1 else "on", data="settled.data")
                deck += "\n".join(law_lines(law) + [
                    "fix 1 grains nve/sphere disc", "fix 2 all enforce2d",
                    "fix 3 grains gravity 9.81 vector 0 -1 0",
                    f"timestep {DT!r}", "thermo 5000", f"run {args.steps}"]) + "\n"
                tag = f"{law.replace('/', '_').replace(':', '_')}_np{nprocs}_{rep}"
                log = run_deck(engine, folder, tag, deck, nprocs)
                (loop, *_) = readers.loop_times(log)
                rate = loop.atom_steps_per_s / 1e6
                results[(law, nprocs)] = max(results.get((law, nprocs), 0.0), rate)
                print(f"  run {rep} np {nprocs} {law:26s} {rate:7.2f} M atom-steps/s", flush=True)

    print(f"\n{natoms} atoms, {args.steps} steps, dt {DT:g} s; million atom-steps per second "
          f"(best of {args.repeat}; ratio to the fastest built-in on the same rank count)")
    header = "| law | " + " | ".join(f"np {p} | ratio" for p in args.nprocs) + " |"
    print(header)
    print("|" + "---|" * (1 + 2 * len(args.nprocs)))
    for law in LAWS:
        cells = []
        for p in args.nprocs:
            fastest = max(results[(b, p)] for b in BUILTIN)
            cells += [f"{results[(law, p)]:.2f}", f"{results[(law, p)] / fastest:.2f}"]
        print(f"| {law} | " + " | ".join(cells) + " |")
    print("\nside by side (same specimen, same steps, round-robin):")
    for law, ref in PAIRS:
        print("  " + "; ".join(f"np {p}: {law} / {ref} = {results[(law, p)] / results[(ref, p)]:.3f}"
                               for p in args.nprocs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
