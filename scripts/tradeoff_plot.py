#!/usr/bin/python3
"""Error against speed from `vibrobed tradeoff`'s tradeoff.csv (docs/tradeoff.md).

Usage: scripts/tradeoff_plot.py --in docs/results/tradeoff --out docs/images/tradeoff.png \
           [--mark accurate=0 --mark default=25 ...]

One panel per observable (temperature profile, density profile, lambda, intruder D): the
error of each setting against the reference (absolute, in %) against its speed, simulated
seconds per CPU second of the main bed. Error bars are one standard error of the difference
(seed-to-seed spread); the grey band is twice the reference's own standard error. Settings
with runs stopped by the watchdog are drawn hollow. Points are labelled with their value when
the difference exceeds two standard errors; --mark NAME=ROW labels a row (a preset).
"""
import argparse
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_rows(path):
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines))


def num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v


PANELS = [
    ("T_profile_err_rel", "T_profile_noise_rel", "granular temperature profile T(y)\n"
     "(density-weighted relative RMS difference)"),
    ("n_profile_err_rel", "n_profile_noise_rel", "density profile n(y)\n(relative RMS difference)"),
    ("dlambda_rel", "dlambda_pooled_sigma_rel", "wavelength lambda (wavelength scene)\n|relative difference|"),
    ("dD_rel", "dD_sigma_rel", "intruder D (d_I = 7 d0, m_I = m0)\n|relative difference|"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--in", dest="inp", default="docs/results/tradeoff")
    ap.add_argument("--out", default="docs/images/tradeoff.png")
    ap.add_argument("--mark", action="append", default=[], help="NAME=ROW, e.g. fast=12")
    args = ap.parse_args()

    rows = read_rows(os.path.join(args.inp, "tradeoff.csv"))
    marks = {}
    for m in args.mark:
        name, _, row = m.partition("=")
        marks.setdefault(row, []).append(name)

    knobs = []
    for r in rows:
        if r["knob"] not in knobs:
            knobs.append(r["knob"])
    cmap = plt.get_cmap("tab10")
    colour = {k: cmap(i % 10) for i, k in enumerate(knobs)}
    ref = rows[0]

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for ax, (err_key, noise_key, title) in zip(axes.flat, PANELS):
        ref_noise = 100 * num(ref[noise_key])
        if math.isfinite(ref_noise):
            ax.axhspan(0, 2 * ref_noise, color="0.88", zorder=0,
                       label="2 x reference's own standard error")
        seen = set()
        for r in rows:
            if r["same_as"] != "-1":
                continue
            cpu = num(r["bed_cpu_s_per_sim_s"])
            err = abs(100 * num(r[err_key]))
            sig = 100 * num(r[noise_key])
            if not (math.isfinite(cpu) and cpu > 0 and math.isfinite(err)):
                continue
            speed = 1.0 / cpu
            stopped = sum(int(r[k]) for k in ("bed_stopped", "wave_stopped", "intr_stopped"))
            label = r["knob"] if r["knob"] not in seen else None
            seen.add(r["knob"])
            ax.errorbar(speed, err, yerr=sig if math.isfinite(sig) else None, fmt="o",
                        color=colour[r["knob"]], mfc="none" if stopped else colour[r["knob"]],
                        ms=6, capsize=2, label=label, zorder=3)
            text = r["value"] if r["knob"] != "reference" else "ref"
            names = marks.get(r["row"], [])
            if names:
                text = "/".join(names) + ("" if text in names else " (" + text + ")")
            elif not (math.isfinite(sig) and err > 2 * sig):
                continue  # label only the presets and the significant differences
            ax.annotate(text, (speed, err), textcoords="offset points", xytext=(4, 3),
                        fontsize=6.5, color="black" if names else "0.35",
                        fontweight="bold" if names else "normal")
        ax.set_xscale("log")
        ax.set_xlabel("speed: simulated s per CPU s (main bed, N = 180)")
        ax.set_ylabel("error against the reference [%]")
        ax.set_title(title, fontsize=10)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3, which="both")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("vibrobed tradeoff: error against speed, one knob at a time from the reference "
                 "(hollow: some runs stopped by the watchdog)", fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
