#!/usr/bin/env python3
"""Tables and figures of the manipulation study (docs/manipulation.md) from the CSVs that
scripts/manipulation.sh writes with `vibrobed wavelength`, `analyze` and `select`.

Usage:
    python3 scripts/manipulation_figures.py RESULTS_DIR IMAGES_DIR

RESULTS_DIR is docs/results/manipulation: map/f<F>_g<G>/{diffusion,fit,immobile}.csv,
map/wavelength_{aperiodic,periodic}_g<G>/wavelength.csv, selectivity*/selectivity.csv and
sensitivity/<variant>/fit.csv. Writes map/summary.csv (every point: D, held fraction, both
wavelengths and both stability verdicts), map/exponents.csv (Eq. 8 refitted per f and Gamma),
sensitivity/summary.csv, and the figures fig_map_*.png, fig_selectivity.png into IMAGES_DIR.
Needs only Debian's python3-matplotlib and python3-numpy. Parts whose files are missing are
skipped and listed.
"""
import csv
import glob
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

D0 = 1.5e-3  # granule diameter of every scene of the study [m]
CM2 = 1e4


def read_csv(path):
    """Rows (dicts) and the '# meta:' values of a vibrobed CSV file."""
    meta, lines = {}, []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                m = re.match(r"# meta: (\S+) = (\S+)", line)
                if m:
                    meta[m.group(1)] = float(m.group(2))
                continue
            lines.append(line)
    return list(csv.DictReader(lines)), meta


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def conditions(res):
    out = []
    for d in glob.glob(os.path.join(res, "map", "f*_g*")):
        m = re.match(r"f([\d.]+)_g([\d.]+)$", os.path.basename(d))
        if m and os.path.exists(os.path.join(d, "diffusion.csv")):
            out.append((float(m.group(1)), float(m.group(2)), d))
    return sorted(out)


def box_wavelengths(res):
    """{(f, gamma): lambda [m]} of the periodic W = 30 d0 box: twice the time-averaged h(x)'s
    peak (the time average sees lambda/2 of the f/2 pattern, docs/reproduction.md); its
    stroboscopic lambda = W is beyond the autocorrelation's lags (< W). nan: no pattern."""
    lam = {}
    for path in glob.glob(os.path.join(res, "map", "wavelength_periodic_g*", "wavelength.csv")):
        rows, _ = read_csv(path)
        for r in rows:
            if r["sweep"] == "f":
                v = 2 * num(r["lambda_time_avg_m"])
                lam[(num(r["f_hz"]), num(r["gamma"]))] = v if v >= 5 * D0 else float("nan")
    return lam


def wavelengths(res, kind):
    """{(f, gamma): stroboscopic lambda [m] (nan: no significant pattern)} of one box."""
    lam = {}
    for path in glob.glob(os.path.join(res, "map", f"wavelength_{kind}_g*", "wavelength.csv")):
        rows, _ = read_csv(path)
        for r in rows:
            if r["sweep"] == "f":
                v = num(r["lambda_strobe_m"])
                # Peaks below 5 d0 are the packing order of neighbouring disks at the smallest
                # lags, not a pattern (docs/reproduction.md): no pattern.
                lam[(num(r["f_hz"]), num(r["gamma"]))] = v if v >= 5 * D0 else float("nan")
    return lam


def map_tables(res, img, missing):
    conds = conditions(res)
    if not conds:
        missing.append("map/f*_g*/diffusion.csv")
        return
    lam_free = wavelengths(res, "aperiodic")
    lam_box = box_wavelengths(res)
    summary, exps = [], []
    for f, g, d in conds:
        rows, meta = read_csv(os.path.join(d, "diffusion.csv"))
        W = meta.get("container_width_m", 30 * D0)
        held = {}
        if os.path.exists(os.path.join(d, "immobile.csv")):
            for r in read_csv(os.path.join(d, "immobile.csv"))[0]:
                held[(num(r["mass_ratio"]), round(num(r["diameter_ratio"]), 3))] = r
        lf = lam_free.get((f, g), float("nan"))
        lb = lam_box.get((f, g), float("nan"))
        for r in rows:
            m, dd = num(r["mass_ratio"]), round(num(r["diameter_ratio"]), 3)
            D = num(r["D_m2ps"])
            h = held.get((m, dd), {})
            summary.append({
                "frequency_hz": f, "gamma": g, "mass_ratio": m, "diameter_ratio": dd,
                "trials": r["trials"], "D_m2ps": D, "D_stderr_m2ps": num(r["D_stderr_m2ps"]),
                "held_fraction": num(h.get("fraction")), "held_lo95": num(h.get("lo95")),
                "held_hi95": num(h.get("hi95")),
                "mean_bottom_height_m": num(r["mean_bottom_height_m"]),
                "lambda_box_m": lb, "lambda_free_strobe_m": lf, "W_m": W,
                # Eq. 9 as derived: D <= f lambda^2 / 8; the periodic box's pattern is lambda = W.
                "stable_lambda_W": int(D <= f * W * W / 8) if D == D else "",
                "stable_lambda_free": (int(D <= f * lf * lf / 8) if lf == lf and D == D
                                       else "no_pattern"),
            })
        fits, _ = read_csv(os.path.join(d, "fit.csv"))
        for fr in fits:
            if fr["label"] == "unweighted":
                exps.append({"frequency_hz": f, "gamma": g, "k_m2ps": num(fr["k_m2ps"]),
                             "k_stderr_m2ps": num(fr["k_stderr_m2ps"]),
                             "alpha": num(fr["alpha"]), "alpha_stderr": num(fr["alpha_stderr"]),
                             "beta": num(fr["beta"]), "beta_stderr": num(fr["beta_stderr"]),
                             "r_squared": num(fr["r_squared"]), "n": fr["n"]})
    write_rows(os.path.join(res, "map", "summary.csv"), summary,
               "# vibrobed manipulation map summary v1\n# every (f, Gamma, m, d): D (bootstrap "
               "stderr), fraction of trials held within +-lambda/4 (lambda = W = 30 d0) over "
               "[0.2, 1.4] s since insertion (Wilson 95 %), lambda in the periodic W = 30 d0 box "
               "(twice the time-averaged peak) and the stroboscopic lambda of the aperiodic "
               "W = 100 d0 box (nan: no significant pattern; peaks below 5 d0, the packing "
               "order, count as none), and Eq. 9 (D <= f lambda^2 / 8) with lambda = W and with "
               "the free lambda\n")
    write_rows(os.path.join(res, "map", "exponents.csv"), exps,
               "# vibrobed manipulation map exponents v1\n# Eq. 8 D = k (m/m0)^alpha "
               "(d/d0)^beta refitted at every (f, Gamma): least squares in ln D over the 16 "
               "types (analyze's unweighted fit)\n")

    gammas = sorted({g for _, g, _ in conds})
    masses = sorted({s["mass_ratio"] for s in summary})
    diams = sorted({s["diameter_ratio"] for s in summary})
    styles = {2.5: ":", 3.6: "-", 5.0: "--"}
    # D against f per type: one panel per diameter, a colour per mass, a line style per Gamma.
    fig, axes = plt.subplots(1, len(diams), figsize=(4 * len(diams), 4), sharey=True,
                             squeeze=False)
    axes = axes[0]
    for ax, dd in zip(axes, diams):
        for mi, m in enumerate(masses):
            for g in gammas:
                pts = sorted((s["frequency_hz"], s["D_m2ps"] * CM2, s["D_stderr_m2ps"] * CM2)
                             for s in summary if s["diameter_ratio"] == dd
                             and s["mass_ratio"] == m and s["gamma"] == g and s["D_m2ps"] > 0)
                if not pts:
                    continue
                ax.errorbar([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts],
                            color=f"C{mi}", ls=styles.get(g, "-."), marker="o", ms=3,
                            capsize=2, label=f"m={m:g} m0, Gamma={g:g}")
        fs = sorted({s["frequency_hz"] for s in summary})
        W = summary[0]["W_m"]
        ax.plot(fs, [f * W * W / 8 * CM2 for f in fs], "k-", lw=2, alpha=0.3,
                label="D_max = f W^2/8")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("f [Hz]")
        ax.set_title(f"d = {dd:g} d0")
    axes[0].set_ylabel("D [cm^2/s]")
    axes[-1].legend(fontsize=6, ncol=1)
    fig.tight_layout()
    fig.savefig(os.path.join(img, "fig_map_D_vs_f.png"), dpi=110)
    plt.close(fig)

    # Stable region in (m, d) per f at Gamma = 3.6 (measured D against D_max with lambda = W).
    g0 = 3.6 if 3.6 in gammas else gammas[0]
    fs = sorted({s["frequency_hz"] for s in summary if s["gamma"] == g0})
    fig, axes = plt.subplots(1, len(fs), figsize=(2.6 * len(fs), 3), sharey=True, squeeze=False)
    axes = axes[0]
    for ax, f in zip(axes, fs):
        for s in summary:
            if s["gamma"] != g0 or s["frequency_hz"] != f:
                continue
            ok = s["stable_lambda_W"] == 1
            ax.scatter(s["mass_ratio"], s["diameter_ratio"], s=30 + 150 * (s["held_fraction"]
                       if s["held_fraction"] == s["held_fraction"] else 0),
                       c="tab:green" if ok else "tab:red", edgecolors="k", lw=0.5)
        ax.set_xscale("log", base=2)
        ax.set_title(f"f = {f:g} Hz")
        ax.set_xlabel("m/m0")
    axes[0].set_ylabel("d/d0")
    fig.suptitle(f"Gamma = {g0:g}: green D <= f W^2/8 (stable), red unstable; "
                 "marker area: fraction held within +-W/4", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(img, "fig_map_stable_region.png"), dpi=110)
    plt.close(fig)

    # Exponents against f per Gamma.
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    for key, ax, paper in (("alpha", axes[0], -0.74), ("beta", axes[1], 0.37)):
        for g in gammas:
            pts = sorted((e["frequency_hz"], e[key], e[key + "_stderr"]) for e in exps
                         if e["gamma"] == g)
            ax.errorbar([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts],
                        ls=styles.get(g, "-."), marker="o", capsize=2, label=f"Gamma = {g:g}")
        ax.axhline(paper, color="k", lw=1, alpha=0.5, label=f"paper ({paper})")
        ax.set_xlabel("f [Hz]")
        ax.set_ylabel(key)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(img, "fig_map_exponents.png"), dpi=110)
    plt.close(fig)


def write_rows(path, rows, header):
    if not rows:
        return
    with open(path, "w") as f:
        f.write(header)
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def selectivity(res, img, missing):
    path = os.path.join(res, "selectivity", "selectivity.csv")
    if not os.path.exists(path):
        missing.append("selectivity/selectivity.csv")
        return
    rows, _ = read_csv(path)
    pairs = sorted({r["pair"] for r in rows})
    gammas = sorted({num(r["gamma"]) for r in rows})
    fig, axes = plt.subplots(len(gammas), len(pairs), figsize=(4 * len(pairs), 3 * len(gammas)),
                             squeeze=False, sharex=True, sharey=True)
    for i, g in enumerate(gammas):
        for j, p in enumerate(pairs):
            ax = axes[i][j]
            for mode, ls in (("pair", "-"), ("solo", ":")):
                sel = sorted((num(r["frequency_hz"]), r) for r in rows
                             if r["pair"] == p and r["mode"] == mode and num(r["gamma"]) == g
                             and num(r["horizontal_amplitude_m"]) == 0)
                if not sel:
                    continue
                f = [s[0] for s in sel]
                for key, c, lab in (("p_a", "C0", "A held"), ("p_b", "C1", "B held")):
                    ax.plot(f, [num(s[1][key]) for s in sel], color=c, ls=ls, marker="o", ms=3,
                            label=f"{lab} ({'same bed' if mode == 'pair' else 'alone'})")
                    if mode == "pair":
                        ax.fill_between(f, [num(s[1][key + "_lo95"]) for s in sel],
                                        [num(s[1][key + "_hi95"]) for s in sel], color=c,
                                        alpha=0.15)
            ax.set_title(f"{p.replace('_', ' ')}, Gamma = {g:g}", fontsize=8)
            ax.set_ylim(-0.02, 1.02)
            if i == len(gammas) - 1:
                ax.set_xlabel("f [Hz]")
            if j == 0:
                ax.set_ylabel("fraction held")
    axes[0][-1].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(img, "fig_selectivity.png"), dpi=110)
    plt.close(fig)


def sensitivity(res, missing):
    rows = []
    for d in sorted(glob.glob(os.path.join(res, "sensitivity", "*"))):
        p = os.path.join(d, "fit.csv")
        if not os.path.exists(p):
            continue
        for fr in read_csv(p)[0]:
            if fr["label"] == "unweighted":
                failed = 0
                fp = os.path.join(d, "failures.txt")
                if os.path.exists(fp):
                    failed = sum(1 for line in open(fp) if line.strip())
                rows.append({"variant": os.path.basename(d), "k_m2ps": num(fr["k_m2ps"]),
                             "k_stderr_m2ps": num(fr["k_stderr_m2ps"]), "alpha": num(fr["alpha"]),
                             "alpha_stderr": num(fr["alpha_stderr"]), "beta": num(fr["beta"]),
                             "beta_stderr": num(fr["beta_stderr"]), "n": fr["n"]})
    if not rows:
        missing.append("sensitivity/*/fit.csv")
        return
    base = next((r for r in rows if r["variant"] == "base"), None)
    for r in rows:
        if base:
            s = math.hypot(r["alpha_stderr"], base["alpha_stderr"])
            r["alpha_shift_sigma"] = (r["alpha"] - base["alpha"]) / s if s > 0 else float("nan")
            s = math.hypot(r["beta_stderr"], base["beta_stderr"])
            r["beta_shift_sigma"] = (r["beta"] - base["beta"]) / s if s > 0 else float("nan")
        r["alpha_to_paper_sigma"] = (r["alpha"] + 0.74) / math.hypot(r["alpha_stderr"], 0.07)
    write_rows(os.path.join(res, "sensitivity", "summary.csv"), rows,
               "# vibrobed manipulation sensitivity summary v1\n# Eq. 8 fitted in ln D on reduced "
               "ensembles (d = 3, 7, 15, 23 d0; m = 1, 8 m0), one knob changed from base; shifts "
               "from base and the distance to the paper's alpha = -0.74 +- 0.07 in combined "
               "standard errors\n")


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    res, img = sys.argv[1], sys.argv[2]
    os.makedirs(img, exist_ok=True)
    missing = []
    map_tables(res, img, missing)
    selectivity(res, img, missing)
    sensitivity(res, missing)
    for m in missing:
        print(f"skipped (no file): {m}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
