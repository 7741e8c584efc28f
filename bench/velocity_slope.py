"""How phi moves with shear velocity, fitted over specimens and velocities (issue 5, parts 2 and 4).

    .venv/bin/python bench/velocity_slope.py runs/maru2019_fast runs/maru2019_seeds runs/maru2019_seed4 \\
        runs/maru2019_seeds_v5 runs/maru2019_seed4_v5 runs/maru2019_seeds_v30 --laws spring

Why: one specimen's peak is one realisation of a chaotic trajectory, so two protocols run on
the same specimen differ by about 1.1 degrees of phi whatever they change (velocity_pairs.py).
Resolving a 0.5 degree difference between 1 and 5 mm/s directly would take some 22 specimens
at 1 mm/s. A slope fitted over a wide lever (5 to 30 mm/s), where the slow runs are cheap,
bounds the 1 to 5 mm/s difference with far fewer runs, under a stated model of how phi
depends on velocity.

The run folders are pooled as in velocity_pairs.py (same Delta t ratio and shear distance,
no test twice at one velocity). phi (eq. 10 through the origin, peak strengths) is taken for
each specimen (law, size, seed) at each velocity over every load of the study, or over
``--loads`` only; a specimen-velocity with fewer loads is left out. Then, per law and size,
ordinary least squares with one intercept per specimen (statsmodels):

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

import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm

sys.path.insert(0, str(Path(__file__).resolve().parent))
import velocity_pairs  # noqa: E402  (pooling and protocol rules are the same)

from shearbox import analysis  # noqa: E402
from shearbox.report import markdown_table  # noqa: E402

MODELS = {"linear in V": np.asarray, "sqrt V": np.sqrt, "ln V": np.log}
INVERSE = {"linear in V": lambda y: y, "sqrt V": lambda y: y * y, "ln V": math.exp}
HAS_LIMIT = {"linear in V", "sqrt V"}     # g(0) = 0; ln V has no quasi-static limit
TOLERANCE_DEG = 0.5


def specimen_phis(results: pd.DataFrame, loads: set[float] | None = None) -> pd.DataFrame:
    """One row per (law, size, seed, velocity) complete at every load: phi through the
    origin. ``loads``: use only these loads (kPa), for every specimen."""
    done = results[results["complete"].astype(bool)]
    if loads is not None:
        done = done[done["sigma_kpa"].isin(loads)]
        wanted = {key: set(loads) for key in done.groupby(["law", "n_particles"]).groups}
    else:
        wanted = results.groupby(["law", "n_particles"])["sigma_kpa"].agg(set).to_dict()
    rows = []
    for (law, n, seed, v), g in done.groupby(["law", "n_particles", "seed", "velocity_mm_s"]):
        if set(g["sigma_kpa"]) != wanted[(law, n)]:
            print(f"left out: {law}, {n} discs, seed {seed} at {v:g} mm/s: complete at "
                  f"{len(g)} of {len(wanted[(law, n)])} loads\n")
            continue
        fit = analysis.fit_through_origin(g["sigma_kpa"], g["tau_peak_kpa"])
        rows.append({"law": law, "n_particles": int(n), "seed": int(seed),
                     "velocity_mm_s": float(v), "phi_deg": fit.phi_deg,
                     "inertial_number": float(g["inertial_number"].max())})
    return pd.DataFrame(rows)


def _on_lever(phis: pd.DataFrame) -> pd.DataFrame:
    """Only specimens seen at two velocities or more say anything about the slope."""
    counts = phis.groupby("seed")["velocity_mm_s"].transform("nunique")
    return phis[counts >= 2].assign(specimen=lambda d: d["seed"].astype(str))


def fit_models(phis: pd.DataFrame, protocol: float, target: float) -> pd.DataFrame:
    """One row per model of phi(V) for one law and size: slope, predicted
    phi(protocol) - phi(target) with its 95 % interval, residual SD, lack-of-fit p."""
    data = _on_lever(phis)
    if data.empty:
        return pd.DataFrame()
    levels = data["velocity_mm_s"].nunique()
    free = smf.ols("phi_deg ~ C(specimen) + C(velocity_mm_s)", data=data).fit() if levels > 2 else None
    rows = []
    for name, g in MODELS.items():
        data = data.assign(g=g(data["velocity_mm_s"].to_numpy(float)))
        model = smf.ols("phi_deg ~ C(specimen) + g", data=data).fit()
        lever = float(g(np.array([protocol]))[0] - g(np.array([target]))[0])
        low, high = (lever * model.conf_int(0.05).loc["g"]).sort_values()
        lack_of_fit = math.nan
        if free is not None and free.df_resid > 0:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                lack_of_fit = float(anova_lm(model, free)["Pr(>F)"].iloc[1])
        # on the 95 % bound of the slope: the fastest V whose phi stays within the
        # tolerance of phi(target), and of the V -> 0 limit (the threshold of part 4)
        steepest = float(np.abs(model.conf_int(0.05).loc["g"]).max())
        step = TOLERANCE_DEG / steepest
        v_within_target = INVERSE[name](float(g(np.array([target]))[0]) + step)
        v_quasi_static = INVERSE[name](step) if name in HAS_LIMIT else math.nan
        rows.append({"model": name, "specimens": data["seed"].nunique(), "phis": len(data),
                     "slope": float(model.params["g"]), "slope_se": float(model.bse["g"]),
                     "slope_p": float(model.pvalues["g"]),
                     "dphi": lever * float(model.params["g"]), "low": float(low),
                     "high": float(high), "residual_sd": math.sqrt(model.scale),
                     "df": int(model.df_resid), "lack_of_fit_p": lack_of_fit,
                     "v_within_target": v_within_target, "v_quasi_static": v_quasi_static,
                     "within": bool(-TOLERANCE_DEG <= low and high <= TOLERANCE_DEG)})
    return pd.DataFrame(rows)


def measured_difference(phis: pd.DataFrame, protocol: float, target: float) -> dict | None:
    """phi(protocol) - phi(target) from the free-level model, when both were run."""
    data = _on_lever(phis)
    if not {protocol, target} <= set(data["velocity_mm_s"]):
        return None
    data = data.assign(level=data["velocity_mm_s"].map(lambda v: f"v{v:g}"))
    model = smf.ols(f"phi_deg ~ C(specimen) + C(level, Treatment('v{target:g}'))",
                    data=data).fit()
    term = f"C(level, Treatment('v{target:g}'))[T.v{protocol:g}]"
    low, high = model.conf_int(0.05).loc[term]
    both = data.groupby("seed")["velocity_mm_s"].agg(lambda v: {protocol, target} <= set(v))
    return {"dphi": float(model.params[term]), "low": float(low), "high": float(high),
            "specimens_at_both": int(both.sum()), "df": int(model.df_resid)}


_f = velocity_pairs._f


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
    phis = specimen_phis(results, set(args.loads) if args.loads else None)
    drawn = False
    for (law, n), group in phis.groupby(["law", "n_particles"]):
        print(f"## {law}, {n} discs: φ per specimen and velocity\n")
        grid = group.pivot(index="seed", columns="velocity_mm_s", values="phi_deg")
        table = grid.map(lambda x: _f(x, ".2f"))
        table.columns = [f"φ at {v:g} mm/s (°)" for v in grid.columns]
        print(markdown_table(table.reset_index().rename(columns={"seed": "specimen (seed)"})))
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
