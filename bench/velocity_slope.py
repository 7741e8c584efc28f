"""How phi moves with shear velocity, fitted over specimens and velocities (issue 5, parts 2 and 4).

    .venv/bin/python bench/velocity_slope.py runs/maru2019_fast runs/maru2019_seeds runs/maru2019_seed4 \\
        runs/maru2019_seeds_v5 runs/maru2019_seed4_v5 runs/maru2019_seeds_v30 --laws spring

Why: one specimen's peak is one realisation of a chaotic trajectory, so two protocols run on
the same specimen differ by about 1.1 degrees of phi whatever they change (velocity_pairs.py).
Resolving a 0.5 degree difference between 1 and 5 mm/s directly would take some 22 specimens
at 1 mm/s. A slope fitted over a wide lever (5 to 30 mm/s), where the slow runs are cheap,
bounds the 1 to 5 mm/s difference with far fewer runs, under a stated model of how phi
depends on velocity.

The run folders are pooled as in velocity_pairs.py (shearbox.compare.pool: their cases may
differ only in the shear velocity; no test twice at one velocity). phi (eq. 10 through the
origin, on --strength, tau_f by default) is taken for each specimen (law, size, seed) at
each velocity by the one per-specimen rule (shearbox.statistics.specimen_phis: usable at
every load of the study, or at ``--loads`` only). Then, per law and size, ordinary least
squares with one intercept per specimen (shearbox.statistics.rate_fits, statsmodels):

* ``phi ~ specimen + b * g(V)`` for g(V) = V (linear in the inertial number I, the leading
  order for a contact law without rate-dependent friction), sqrt(V) and ln(V) (steeper at
  the slow end; sensitivity only). The predicted phi(protocol) - phi(target) is
  b * (g(protocol) - g(target)) with its 95 % interval;
* on the 95 % bound of b: the fastest V at which phi stays within 0.5 degree of phi(target),
  and, for V and sqrt(V), of its V -> 0 limit, with that V's inertial number at the
  lowest load (part 4);
* ``phi ~ specimen + velocity`` (one free level a velocity): the lack-of-fit F-test of each
  model against it, and, when the target velocity was run, the measured difference.

Prints Markdown (docs/speed_accuracy.md quotes it). Specimens at one velocity only carry no
information on the slope and are left out of the fits.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import velocity_pairs  # noqa: E402  (pooling and protocol rules are the same)

from shearbox import statistics  # noqa: E402
from shearbox.report import markdown_table  # noqa: E402

MODELS = {m.name: m.g for m in statistics.RATE_MODELS}
TOLERANCE_DEG = 0.5
BY = velocity_pairs.BY


def specimen_phis(results: pd.DataFrame, loads: set[float] | None = None,
                  strength: str = "tau_f_kpa", admit: str = "critical_state") -> pd.DataFrame:
    """One row per (law, size, specimen, velocity) usable at every load of the study (of
    its law and size, across all velocities), or at ``loads`` only: the one per-specimen
    rule, statistics.specimen_phis."""
    phis, left_out = statistics.specimen_phis(results, by=BY, value=strength, admit=admit,
                                              loads=loads, loads_by=("law", "n_particles"))
    for line in left_out:
        print(f"left out: {line}\n")
    if len(phis):
        top = results.groupby(list(BY))["inertial_number"].max()
        phis["inertial_number"] = [float(top[tuple(r[c] for c in BY)]) for _, r in phis.iterrows()]
    return phis


def fit_models(phis: pd.DataFrame, protocol: float, target: float) -> pd.DataFrame:
    """statistics.rate_fits: phi ~ specimen + b g(V) for each model of RATE_MODELS."""
    return statistics.rate_fits(phis, protocol, target, tolerance_deg=TOLERANCE_DEG)


def measured_difference(phis: pd.DataFrame, protocol: float, target: float) -> dict | None:
    """statistics.measured_rate_difference: one free level a velocity."""
    return statistics.measured_rate_difference(phis, protocol, target)


_f = velocity_pairs._f


def _on_lever(phis: pd.DataFrame) -> pd.DataFrame:
    counts = phis.groupby("specimen")["velocity_mm_s"].transform("nunique")
    return phis[counts >= 2]


def slope_figure(phis: pd.DataFrame, fits: pd.DataFrame, path: Path, title: str,
                 marks: dict[str, float]) -> None:
    """phi against V for every specimen (thin), their mean per velocity, and the linear and
    sqrt fits of ``fits`` (fit_models) drawn from V = 0 through the specimens' mean
    intercept."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = _on_lever(phis)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    for seed, g in data.groupby("seed"):
        g = g.sort_values("velocity_mm_s")
        ax.plot(g["velocity_mm_s"], g["phi_deg"], "o-", color="0.7", lw=0.8, ms=3)
        ax.annotate(f"s{seed}", (g["velocity_mm_s"].iloc[-1], g["phi_deg"].iloc[-1]),
                    xytext=(3, 0), textcoords="offset points", fontsize=7, color="0.5")
    means = data.groupby("velocity_mm_s")["phi_deg"].mean()
    ax.plot(means.index, means.to_numpy(), "ks", ms=6, label="mean over the specimens run")
    speeds = np.linspace(0.0, data["velocity_mm_s"].max(), 200)
    slopes = fits.set_index("model")["slope"]
    for name, style in (("linear in V", "-"), ("sqrt V", "--")):
        g, b = MODELS[name], float(slopes[name])
        offset = float((data["phi_deg"] - b * g(data["velocity_mm_s"].to_numpy(float))).mean())
        ax.plot(speeds, offset + b * g(speeds), "C0", ls=style, label=f"fit, {name} (b = {b:+.3f})")
    for label, v in marks.items():
        ax.axvline(v, color="0.4", ls=":", lw=0.8)
        ax.annotate(label, (v, ax.get_ylim()[0]), xytext=(2, 2), textcoords="offset points",
                    fontsize=7, color="0.3", rotation=90, va="bottom")
    ax.set_xlabel("shear velocity V (mm/s)")
    ax.set_ylabel("φ, eq. (10) through the origin (°)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> int:
    ap = velocity_pairs.run_dir_arguments(__doc__)
    ap.add_argument("--loads", nargs="*", type=float, default=None,
                    help="fit phi over these loads (kPa) only (default: every load of the study)")
    ap.add_argument("--protocol", type=float, default=5.0,
                    help="the recommended protocol's velocity, mm/s (default 5)")
    ap.add_argument("--target", type=float, default=1.0,
                    help="the paper-faithful velocity, mm/s (default 1)")
    ap.add_argument("--figure", type=Path, default=None,
                    help="write phi against V of the first law and size with a slope here (PNG)")
    args = ap.parse_args(argv)
    results = velocity_pairs.pooled(args)
    if results is None:
        return 2
    phis = specimen_phis(results, set(args.loads) if args.loads else None, args.strength,
                         args.admit)
    drawn = False
    for (law, n), group in phis.groupby(["law", "n_particles"]):
        print(f"## {law}, {n} discs: φ per specimen and velocity\n")
        grid = group.pivot(index="specimen", columns="velocity_mm_s", values="phi_deg")
        table = grid.map(lambda x: _f(x, ".2f"))
        table.columns = [f"φ at {v:g} mm/s (°)" for v in grid.columns]
        print(markdown_table(table.reset_index()))
        means = group.groupby("velocity_mm_s").agg(phi=("phi_deg", "mean"), sd=("phi_deg", "std"),
                                                   k=("phi_deg", "size"), I=("inertial_number", "max"))
        print("\n" + markdown_table(pd.DataFrame({
            "V (mm/s)": [f"{v:g}" for v in means.index], "specimens": means["k"],
            "mean φ (°)": means["phi"].map(lambda x: _f(x, ".2f")),
            "SD (°)": means["sd"].map(lambda x: _f(x, ".2f")),
            "I at the lowest load": means["I"].map(lambda x: f"{x:.1e}")})))
        fits = fit_models(group, args.protocol, args.target)
        if args.figure and len(fits) and not drawn:
            slope_figure(group, fits, args.figure, f"{law}, {n} discs: φ against shear velocity",
                         {f"target {args.target:g} mm/s": args.target,
                          f"protocol {args.protocol:g} mm/s": args.protocol})
            drawn = True
            print(f"wrote {args.figure}\n")
        i_per_v = float((group["inertial_number"] / group["velocity_mm_s"]).mean())
        if not len(fits):
            print("\nfewer than two velocities on one specimen: no slope\n")
            continue
        print(f"\nφ(V) = specimen + b·g(V); Δφ = φ at {args.protocol:g} − φ at {args.target:g} mm/s "
              f"predicted as b·(g({args.protocol:g}) − g({args.target:g})):\n")
        print(markdown_table(pd.DataFrame({
            "model g(V)": fits["model"], "specimens": fits["specimens"], "φ values": fits["phis"],
            "b (° per unit g)": [f"{b:+.4f} ± {s:.4f}" for b, s in zip(fits["slope"], fits["slope_se"])],
            "p (b = 0)": fits["slope_p"].map(lambda x: _f(x, ".3f")),
            "Δφ (°)": fits["dphi"].map(lambda x: _f(x, "+.2f")),
            "95 % interval (°)": [f"{_f(lo, '+.2f')} to {_f(hi, '+.2f')}" for lo, hi in zip(fits["low"], fits["high"])],
            f"inside ±{TOLERANCE_DEG:g}°": fits["within"].map({True: "yes", False: "no"}),
            "residual SD (°)": fits["residual_sd"].map(lambda x: _f(x, ".2f")),
            "lack-of-fit p": fits["lack_of_fit_p"].map(lambda x: _f(x, ".2f")),
            f"fastest V within {TOLERANCE_DEG:g}° of {args.target:g} mm/s": fits["v_within_target"].map(lambda x: _f(x, ".1f")),
            f"fastest V within {TOLERANCE_DEG:g}° of V → 0": fits["v_quasi_static"].map(lambda x: _f(x, ".1f")),
            "its I at the lowest load": [_f(v * i_per_v, ".1e") for v in fits["v_quasi_static"]]})))
        direct = measured_difference(group, args.protocol, args.target)
        if direct:
            print(f"\nmeasured (one free level a velocity, {direct['specimens_at_both']} specimen(s) "
                  f"at both): Δφ = {direct['dphi']:+.2f}°, 95 % interval "
                  f"{direct['low']:+.2f} to {direct['high']:+.2f}°")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
