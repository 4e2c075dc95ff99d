#!/usr/bin/env python3
"""Draw the paper's figures from the CSV files written by the vibrobed command line.

Usage:
    python3 scripts/figures.py --in DIR --out DIR [--mass 1 --diameter 7]

Draws every figure whose CSV file is present in --in (the others are skipped and listed),
with matplotlib's Agg backend (no display needed). Needs only Debian's python3-matplotlib
and python3-numpy. Exit status 1 when --in holds none of the files below.

CSV format (shared by every file; written by include/vibrobed/analysis/csv.hpp)
-----------------------------------------------------------------------------
- comma separated, no quoting; lines starting with '#' are comments before the header:
  first "# vibrobed <kind> csv v1", then a free-text description, then metadata lines
  "# meta: key = value" (value a number);
- one header line of column names, then one line per row;
- numbers in shortest round-trip decimal form; nan / inf / -inf; booleans 0/1;
- SI units, named in the column (_m, _s, _m2, _m2ps, _hz); ratios are to the granule's
  mass m0 and diameter d0.

Files, the figures drawn from them, their metadata and columns:
  trajectory.csv -> fig1_intruder_tossing.png
      meta: container_width_m, granule_diameter_m, [insertion_time_s]
      t_s, kind (floor | intruder | granule), id, x_m, y_m, radius_m
      (per frame: one floor row with y_m = floor height, the intruder row, and granule rows
      only for frames that are bed snapshots; x wrapped into [0, W))
  msd.csv -> fig2_msd.png (the --mass/--diameter type, default m/m0 = 1, d/d0 = 7)
      meta: container_width_m
      mass_ratio, diameter_ratio, t_s, msd_m2, msd_stderr_m2, count
  diffusion.csv -> fig3_diffusion.png, fig_bottom_height.png (and the fit line of fig2)
      meta: granule_diameter_m, container_width_m
      mass_ratio, diameter_ratio, trials, D_m2ps, D_stderr_m2ps (bootstrap), D_fit_stderr_m2ps,
      intercept_m2, r_squared, fit_t_start_s, fit_t_end_s, mean_bottom_height_m,
      bottom_height_stderr_m
  fit.csv -> the law lines of fig3_diffusion.png
      label, k_m2ps, k_stderr_m2ps, alpha, alpha_stderr, beta, beta_stderr, r_squared,
      reduced_chi_square, n, excluded, weighted, absolute_sigma
      (the first row not labelled "paper" is drawn solid; a "paper" row dashed)
  stability.csv -> fig_stability.png
      meta: f_hz, wavelength_m, D_max_m2ps
      mass_ratio, diameter_ratio, predicted_D_m2ps, stable, boundary_diameter_ratio,
      stable_side (below | above | everywhere | nowhere)
  wavelength.csv -> fig_wavelength.png (one panel per sweep present: f, gamma, N)
      meta: granule_diameter_m, container_width_m
      sweep, f_hz, gamma, N, lambda_time_avg_m, lambda_strobe_m, lambda_ref_m,
      lambda_deep_water_m, layer_depth_m
"""

import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

M2PS_TO_CM2PS = 1e4
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]


class Table:
    """A vibrobed CSV: metadata dict and columns (float arrays, or lists of str)."""

    def __init__(self, path):
        self.path = path
        self.kind = None
        self.meta = {}
        header = None
        rows = []
        with open(path, encoding="utf-8") as f:
            for line in f:
                line = line.rstrip("\n")
                if line.startswith("#"):
                    if self.kind is None and line.startswith("# vibrobed "):
                        self.kind = line.split()[2]
                    if line.startswith("# meta: ") and " = " in line:
                        key, value = line[len("# meta: "):].split(" = ", 1)
                        self.meta[key.strip()] = float(value)
                    continue
                if not line.strip():
                    continue
                if header is None:
                    header = line.split(",")
                else:
                    fields = line.split(",")
                    if len(fields) != len(header):
                        raise ValueError("%s: row with %d fields, header has %d: %s"
                                         % (path, len(fields), len(header), line))
                    rows.append(fields)
        if header is None:
            raise ValueError("%s: no header line" % path)
        self.columns = {}
        for i, name in enumerate(header):
            values = [r[i] for r in rows]
            try:
                self.columns[name] = np.array([float(v) for v in values], dtype=float)
            except ValueError:
                self.columns[name] = values
        self.n = len(rows)

    def __getitem__(self, name):
        if name not in self.columns:
            raise KeyError("%s: no column %r (has %s)" % (self.path, name, ", ".join(self.columns)))
        return self.columns[name]

    def rows_where(self, mask):
        """A copy restricted to the rows where mask is true."""
        sub = object.__new__(Table)
        sub.path, sub.kind, sub.meta = self.path, self.kind, self.meta
        idx = np.flatnonzero(mask)
        sub.columns = {k: (v[idx] if isinstance(v, np.ndarray) else [v[i] for i in idx])
                       for k, v in self.columns.items()}
        sub.n = len(idx)
        return sub


def load(directory, name):
    path = os.path.join(directory, name)
    return Table(path) if os.path.isfile(path) else None


def save(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return path


def fmt_ratio(v):
    return ("%g" % v)


def first_law(fit, paper=False):
    """(k_m2ps, alpha, beta, label) of the first non-paper row (or the paper row)."""
    if fit is None:
        return None
    for i, label in enumerate(fit["label"]):
        if (label == "paper") == paper:
            return fit["k_m2ps"][i], fit["alpha"][i], fit["beta"][i], i
    return None


# --- Fig. 1 --------------------------------------------------------------------------------

def fig1(traj, out_dir):
    W = traj.meta.get("container_width_m", float("nan"))
    d0 = traj.meta.get("granule_diameter_m", 1.0)
    kind = np.array(traj["kind"])
    t = traj["t_s"]
    floor = traj.rows_where(kind == "floor")
    intr = traj.rows_where(kind == "intruder")
    gran = traj.rows_where(kind == "granule")
    snap_times = np.unique(gran["t_s"]) if gran.n else np.array([])
    if len(snap_times) > 6:
        snap_times = snap_times[np.linspace(0, len(snap_times) - 1, 6).round().astype(int)]

    nsnap = len(snap_times)
    fig = plt.figure(figsize=(11, 7 if nsnap else 4))
    gs = fig.add_gridspec(2 if nsnap else 1, max(nsnap, 1),
                          height_ratios=[1, 1.3] if nsnap else [1])
    ax = fig.add_subplot(gs[0, :])
    if floor.n:
        ax.plot(floor["t_s"], floor["y_m"] / d0, color="0.5", lw=0.8, label="floor")
    if intr.n:
        ax.plot(intr["t_s"], (intr["y_m"] - intr["radius_m"]) / d0, color="C3", lw=1.2,
                label="intruder bottom")
        ax2 = ax.twinx()
        ax2.plot(intr["t_s"], intr["x_m"] / d0, color="C0", lw=0.8, alpha=0.7)
        ax2.set_ylabel("intruder x / d0 (wrapped)", color="C0")
        if math.isfinite(W):
            ax2.set_ylim(0, W / d0)
    if "insertion_time_s" in traj.meta:
        ax.axvline(traj.meta["insertion_time_s"], color="k", ls=":", lw=0.8, label="insertion")
    for ts in snap_times:
        ax.axvline(ts, color="C2", lw=0.6, alpha=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("height / d0")
    ax.set_xlim(t.min(), t.max())
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("Intruder tossed by the granular pattern")

    ymax = 1.0
    for i, ts in enumerate(snap_times):
        axs = fig.add_subplot(gs[1, i])
        g = gran.rows_where(gran["t_s"] == ts)
        patches = [Circle((x / d0, y / d0), r / d0) for x, y, r in
                   zip(g["x_m"], g["y_m"], g["radius_m"])]
        axs.add_collection(PatchCollection(patches, facecolor="0.6", edgecolor="none"))
        ymax = max(ymax, float(np.max((g["y_m"] + g["radius_m"]) / d0)) if g.n else 0.0)
        it = intr.rows_where(intr["t_s"] == ts)
        if it.n:
            axs.add_patch(Circle((it["x_m"][0] / d0, it["y_m"][0] / d0), it["radius_m"][0] / d0,
                                 facecolor="C3", edgecolor="k", lw=0.5))
            ymax = max(ymax, float((it["y_m"][0] + it["radius_m"][0]) / d0))
        fl = floor.rows_where(floor["t_s"] == ts)
        if fl.n and math.isfinite(W):
            axs.axhline(fl["y_m"][0] / d0, color="k", lw=1)
        axs.set_title("t = %.2f s" % ts, fontsize=9)
        axs.set_aspect("equal")
        if math.isfinite(W):
            axs.set_xlim(0, W / d0)
        axs.set_xlabel("x / d0", fontsize=8)
        axs.tick_params(labelsize=7)
        if i == 0:
            axs.set_ylabel("y / d0", fontsize=8)
    for axs in fig.axes[2 if intr.n else 1:]:
        axs.set_ylim(-2, ymax + 2)
    return save(fig, out_dir, "fig1_intruder_tossing.png")


# --- Fig. 2 --------------------------------------------------------------------------------

def fig2(msd, diffusion, out_dir, mass, diameter):
    W = msd.meta.get("container_width_m", float("nan"))
    sel = (msd["mass_ratio"] == mass) & (msd["diameter_ratio"] == diameter)
    if not sel.any():
        wanted = (mass, diameter)
        mass, diameter = msd["mass_ratio"][0], msd["diameter_ratio"][0]
        print("figures: msd.csv has no m/m0 = %g, d/d0 = %g curve; drawing m/m0 = %g, d/d0 = %g"
              % (wanted + (mass, diameter)))
        sel = (msd["mass_ratio"] == mass) & (msd["diameter_ratio"] == diameter)
    c = msd.rows_where(sel)
    norm = W * W if math.isfinite(W) and W > 0 else 1.0
    fig, ax = plt.subplots(figsize=(6, 4.2))
    y = c["msd_m2"] / norm
    err = np.nan_to_num(c["msd_stderr_m2"] / norm)
    ax.fill_between(c["t_s"], y - err, y + err, color="C0", alpha=0.25, lw=0, label="± std. error")
    ax.plot(c["t_s"], y, color="C0", lw=1.5, label="ensemble MSD (%d trials)" % int(c["count"][0]))
    if diffusion is not None:
        dsel = (diffusion["mass_ratio"] == mass) & (diffusion["diameter_ratio"] == diameter)
        if dsel.any():
            d = diffusion.rows_where(dsel)
            t0, t1 = d["fit_t_start_s"][0], d["fit_t_end_s"][0]
            tt = np.linspace(t0, t1, 50)
            D, b = d["D_m2ps"][0], d["intercept_m2"][0]
            se = d["D_stderr_m2ps"][0]
            label = "fit 2Dt + b on [%.1f, %.1f] s: D = %.2f" % (t0, t1, D * M2PS_TO_CM2PS)
            if math.isfinite(se):
                label += " ± %.2f" % (se * M2PS_TO_CM2PS)
            ax.plot(tt, (2 * D * tt + b) / norm, "k--", lw=1, label=label + " cm²/s")
    ax.set_xlabel("t since insertion (s)")
    ax.set_ylabel("<Δx²> / W²" if norm != 1.0 else "<Δx²> (m²)")
    ax.set_title("Mean square horizontal displacement, m/m0 = %s, d/d0 = %s"
                 % (fmt_ratio(mass), fmt_ratio(diameter)), fontsize=10)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="upper left")
    return save(fig, out_dir, "fig2_msd.png")


# --- Fig. 3 --------------------------------------------------------------------------------

def fig3(diffusion, fit, out_dir):
    fig, ax = plt.subplots(figsize=(6, 4.5))
    masses = np.unique(diffusion["mass_ratio"])
    law = first_law(fit)
    paper = first_law(fit, paper=True)
    d_line = np.geomspace(max(0.8, diffusion["diameter_ratio"].min() * 0.8),
                          diffusion["diameter_ratio"].max() * 1.2, 100)
    for i, m in enumerate(masses):
        s = diffusion.rows_where(diffusion["mass_ratio"] == m)
        D = s["D_m2ps"] * M2PS_TO_CM2PS
        err = np.nan_to_num(s["D_stderr_m2ps"] * M2PS_TO_CM2PS)
        ok = D > 0
        color = "C%d" % i
        ax.errorbar(s["diameter_ratio"][ok], D[ok], yerr=err[ok], fmt=MARKERS[i % len(MARKERS)],
                    color=color, ms=4, capsize=2, lw=0.8, label="m/m0 = %s" % fmt_ratio(m))
        if law is not None:
            k, a, b, _ = law
            ax.plot(d_line, k * M2PS_TO_CM2PS * m ** a * d_line ** b, "-", color=color, lw=0.8)
        if paper is not None:
            k, a, b, _ = paper
            ax.plot(d_line, k * M2PS_TO_CM2PS * m ** a * d_line ** b, ":", color=color, lw=0.8)
    title = "Horizontal self-diffusion"
    if law is not None:
        i = law[3]
        title += ("\nfit: k = %.1f ± %.1f cm²/s, α = %.2f ± %.2f, β = %.2f ± %.2f"
                  % (fit["k_m2ps"][i] * M2PS_TO_CM2PS, fit["k_stderr_m2ps"][i] * M2PS_TO_CM2PS,
                     fit["alpha"][i], fit["alpha_stderr"][i], fit["beta"][i],
                     fit["beta_stderr"][i]))
    if paper is not None:
        title += "\n(dotted: paper, k = %.1f cm²/s, α = %.2f, β = %.2f)" % (
            paper[0] * M2PS_TO_CM2PS, paper[1], paper[2])
    ax.set_title(title, fontsize=9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("d_I / d0")
    ax.set_ylabel("D (cm²/s)")
    ax.legend(fontsize=8)
    return save(fig, out_dir, "fig3_diffusion.png")


def fig_bottom_height(diffusion, out_dir):
    d0 = diffusion.meta.get("granule_diameter_m", 1.0)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for i, m in enumerate(np.unique(diffusion["mass_ratio"])):
        s = diffusion.rows_where(diffusion["mass_ratio"] == m)
        ax.errorbar(s["diameter_ratio"], s["mean_bottom_height_m"] / d0,
                    yerr=np.nan_to_num(s["bottom_height_stderr_m"] / d0),
                    fmt=MARKERS[i % len(MARKERS)] + "-", color="C%d" % i, ms=4, capsize=2, lw=0.8,
                    label="m/m0 = %s" % fmt_ratio(m))
    ax.axhline(25, color="0.4", ls="--", lw=0.8, label="paper: ~25 d0 for d_I ≥ 5 d0")
    ax.set_xlabel("d_I / d0")
    ax.set_ylabel("mean height of intruder bottom / d0")
    ax.set_title("Intruder bottom height above the mean floor", fontsize=10)
    ax.legend(fontsize=8)
    return save(fig, out_dir, "fig_bottom_height.png")


# --- Wavelength ----------------------------------------------------------------------------

def fig_wavelength(wl, out_dir):
    d0 = wl.meta.get("granule_diameter_m", 1.0)
    sweeps = [s for s in ("f", "gamma", "N") if s in wl["sweep"]]
    sweeps += sorted(set(wl["sweep"]) - set(sweeps))
    xcol = {"f": ("f_hz", "f (Hz)"), "gamma": ("gamma", "Γ"), "N": ("N", "N")}
    fig, axes = plt.subplots(1, len(sweeps), figsize=(5 * len(sweeps), 4), squeeze=False)
    for ax, sweep in zip(axes[0], sweeps):
        s = wl.rows_where(np.array(wl["sweep"]) == sweep)
        col, label = xcol.get(sweep, ("f_hz", sweep))
        order = np.argsort(s[col])
        x = s[col][order]
        ax.plot(x, s["lambda_time_avg_m"][order] / d0, "o", color="C0", label="time-averaged h(x)")
        ax.plot(x, s["lambda_strobe_m"][order] / d0, "s", mfc="none", color="C1",
                label="stroboscopic h(x) (every 2/f)")
        ax.plot(x, s["lambda_ref_m"][order] / d0, "-", color="k", lw=1,
                label="λ/H = 1 + 1.1 f*^-1.32 (reference)")
        ax.plot(x, s["lambda_deep_water_m"][order] / d0, "--", color="0.5", lw=1,
                label="deep-water wave at f/2")
        ax.set_xlabel(label)
        ax.set_ylabel("λ / d0")
        ax.set_title("wavelength vs %s" % label, fontsize=10)
        ax.set_ylim(bottom=0)
    axes[0][0].legend(fontsize=7)
    return save(fig, out_dir, "fig_wavelength.png")


# --- Stability -----------------------------------------------------------------------------

def fig_stability(stab, diffusion, out_dir):
    m_u = np.unique(stab["mass_ratio"])
    d_u = np.unique(stab["diameter_ratio"])
    grid = np.full((len(d_u), len(m_u)), np.nan)
    mi = np.searchsorted(m_u, stab["mass_ratio"])
    di = np.searchsorted(d_u, stab["diameter_ratio"])
    grid[di, mi] = stab["stable"]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    if len(m_u) > 1 and len(d_u) > 1:
        ax.pcolormesh(m_u, d_u, grid, shading="nearest", cmap="RdYlGn", vmin=-0.5, vmax=1.5,
                      alpha=0.5)
    # boundary d(m) where the law predicts D = D_max
    bm, bidx = np.unique(stab["mass_ratio"], return_index=True)
    bd = stab["boundary_diameter_ratio"][bidx]
    ok = np.isfinite(bd) & (bd > 0)
    if ok.any():
        ax.plot(bm[ok], bd[ok], "k-", lw=1.5, label="boundary D = fλ²/8")
    Dmax = stab.meta.get("D_max_m2ps", float("nan"))
    if diffusion is not None and math.isfinite(Dmax):
        D = diffusion["D_m2ps"]
        stable = np.isfinite(D) & (D <= Dmax)
        unstable = np.isfinite(D) & (D > Dmax)
        ax.plot(diffusion["mass_ratio"][stable], diffusion["diameter_ratio"][stable], "o",
                color="darkgreen", ms=4, label="measured D: stable")
        ax.plot(diffusion["mass_ratio"][unstable], diffusion["diameter_ratio"][unstable], "x",
                color="darkred", ms=5, label="measured D: unstable")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(m_u.min(), m_u.max())
    ax.set_ylim(d_u.min(), d_u.max())
    ax.set_xlabel("m_I / m0")
    ax.set_ylabel("d_I / d0")
    ax.set_title("Positionally stable intruders (green), f = %g Hz, λ = %.1f mm,\n"
                 "D_max = fλ²/8 = %.2f cm²/s" % (stab.meta.get("f_hz", float("nan")),
                                                 stab.meta.get("wavelength_m", float("nan")) * 1e3,
                                                 Dmax * M2PS_TO_CM2PS), fontsize=9)
    ax.legend(fontsize=8, loc="best")
    return save(fig, out_dir, "fig_stability.png")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--in", dest="in_dir", required=True, help="directory with the CSV files")
    p.add_argument("--out", dest="out_dir", required=True, help="directory for the PNGs")
    p.add_argument("--mass", type=float, default=1.0, help="m/m0 of the Fig. 2 curve (1)")
    p.add_argument("--diameter", type=float, default=7.0, help="d/d0 of the Fig. 2 curve (7)")
    args = p.parse_args(argv)
    if not os.path.isdir(args.in_dir):
        print("figures: --in %s is not a directory" % args.in_dir, file=sys.stderr)
        return 1
    os.makedirs(args.out_dir, exist_ok=True)

    t = {name: load(args.in_dir, name + ".csv")
         for name in ("trajectory", "msd", "diffusion", "fit", "stability", "wavelength")}
    if all(v is None for v in t.values()):
        print("figures: none of trajectory/msd/diffusion/fit/stability/wavelength.csv in %s"
              % args.in_dir, file=sys.stderr)
        return 1
    jobs = [
        ("fig1_intruder_tossing.png", ["trajectory"], lambda: fig1(t["trajectory"], args.out_dir)),
        ("fig2_msd.png", ["msd"],
         lambda: fig2(t["msd"], t["diffusion"], args.out_dir, args.mass, args.diameter)),
        ("fig3_diffusion.png", ["diffusion"], lambda: fig3(t["diffusion"], t["fit"], args.out_dir)),
        ("fig_bottom_height.png", ["diffusion"], lambda: fig_bottom_height(t["diffusion"],
                                                                           args.out_dir)),
        ("fig_wavelength.png", ["wavelength"], lambda: fig_wavelength(t["wavelength"],
                                                                      args.out_dir)),
        ("fig_stability.png", ["stability"],
         lambda: fig_stability(t["stability"], t["diffusion"], args.out_dir)),
    ]
    for name, needs, draw in jobs:
        missing = [n + ".csv" for n in needs if t[n] is None or t[n].n == 0]
        if missing:
            print("figures: skip %s (no %s)" % (name, ", ".join(missing)))
            continue
        print("figures: wrote %s" % draw())
    return 0


if __name__ == "__main__":
    sys.exit(main())
