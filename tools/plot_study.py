"""The study's figures (its Fig. 6 to 12) from a sweep folder.

Usage: /usr/bin/python3 tools/plot_study.py SWEEP_DIR
Reads SWEEP_DIR/results.csv, exponents.json and each case's profiles.csv (centridem collect
writes the first two); writes SWEEP_DIR/figures/fig06_profiles.png ... fig12_mu_eff.png.
Every figure is drawn with whatever cases exist: a missing scenario, radius or N leaves a
gap or a note, never an error.
"""
import csv
import json
import math
import sys
import traceback
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SCENARIOS = ["Ng", "centrifugal", "centrifugal+coriolis"]
ROTATING = SCENARIOS[1:]
MARKERS = {"Ng": "s", "centrifugal": "o", "centrifugal+coriolis": "^"}
STYLES = {"Ng": "-", "centrifugal": "--", "centrifugal+coriolis": ":"}


def number(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def read_results(folder):
    path = folder / "results.csv"
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        if r.get("status") != "ok":
            continue
        row = dict(r)
        for k, v in r.items():
            x = number(v)
            if x is not None:
                row[k] = x
        out.append(row)
    return out


def read_profiles(path):
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    rows = list(csv.reader(lines))
    head, body = rows[0], rows[1:]
    return {name: [number(r[k]) for r in body] for k, name in enumerate(head)}


def n_colours(rows):
    ns = sorted({r["N"] for r in rows if isinstance(r.get("N"), float)})
    cmap = plt.get_cmap("viridis")
    return {n: cmap(k / max(len(ns) - 1, 1)) for k, n in enumerate(ns)}


def by_scenario(rows, scenario):
    return [r for r in rows if r.get("scenario") == scenario]


def largest_log_r(rows):
    vals = [r["log_R_over_H0"] for r in rows if isinstance(r.get("log_R_over_H0"), float)]
    return max(vals) if vals else None


def at_largest_radius(rows, scenario):
    sel = by_scenario(rows, scenario)
    if scenario == "Ng":
        return sel
    big = largest_log_r(sel)
    return [r for r in sel if r.get("log_R_over_H0") == big]


def n_axis(ax, rows):
    """Log N axis labelled at the values of N present."""
    ns = sorted({r["N"] for r in rows if isinstance(r.get("N"), float)})
    ax.set_xscale("log")
    ax.set_xticks(ns)
    ax.set_xticklabels([f"{n:g}" for n in ns])
    ax.minorticks_off()
    ax.set_xlabel("N")


def note(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="grey")


def empty_figure(path, title, text="no finished cases for this figure"):
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.set_axis_off()
    note(ax, text)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fits(expo, quantity):
    return {f["scenario"]: f for f in expo.get("fits", []) if f.get("quantity") == quantity and f.get("largest_R")}


def fit_label(f):
    err = f.get("error") if f.get("error") is not None else f.get("error_from_points")
    return f"N^{f['exponent']:.3f}" + (f" ± {err:.3f}" if err is not None else "")


def fig06(folder, rows, out):
    present = [s for s in SCENARIOS if by_scenario(rows, s)]
    if not present:
        return empty_figure(out, "Fig. 6: profiles against N")
    colours = n_colours(rows)
    fig, ax = plt.subplots(2, len(present), figsize=(4.2 * len(present), 8), squeeze=False, sharey="row")
    for c, scen in enumerate(present):
        sel = sorted(at_largest_radius(rows, scen), key=lambda r: r["N"])
        big = largest_log_r(sel) if scen != "Ng" else None
        for r in sel:
            path = folder / r["case"] / "profiles.csv"
            if not path.exists():
                continue
            p = read_profiles(path)
            h = r.get("flow_height_d") or max(v for v in p["y_d"] if v is not None)
            keep = [k for k, y in enumerate(p["y_d"]) if y is not None and y <= 1.2 * h]
            y = [p["y_d"][k] for k in keep]
            col = colours.get(r["N"], "k")
            ax[0][c].plot([p["ux_ustar"][k] for k in keep], y, "-", color=col, label=f"N = {r['N']:g}")
            model = "ux_" + str(r.get("I_fit_model", "bagnold"))
            ustar = r.get("u_star")
            if model in p and ustar:
                fy = [(p[model][k] / ustar, p["y_d"][k]) for k in keep if p[model][k] is not None]
                if fy:
                    ax[0][c].plot([a for a, _ in fy], [b for _, b in fy], "--", color=col, lw=0.8)
            ax[1][c].plot([p["phi"][k] for k in keep], y, "-", color=col)
        title = scen + (f", log(R/H0) = {big:g}" if big is not None else "")
        ax[0][c].set_title(title, fontsize=10)
        ax[0][c].set_xlabel("u_x / u*  (dashed: fitted " + ("local" if scen == "centrifugal+coriolis" else "Bagnold") + ")")
        ax[1][c].set_xlabel("solid fraction phi")
        ax[1][c].set_xlim(0, 0.7)
        if sel:
            ax[0][c].legend(fontsize=7)
        else:
            note(ax[0][c], "no cases")
    ax[0][0].set_ylabel("height above the base y/d")
    ax[1][0].set_ylabel("height above the base y/d")
    fig.suptitle("Fig. 6: velocity and solid-fraction profiles against N (largest radius)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def against_radius(rows, out, key, ylabel, title, value=None, hline=None, hlabel=None):
    """One panel per rotating scenario, a line per N; Ng (no radius) as dashed levels."""
    value = value or (lambda r: r.get(key))

    def error(r):  # block-average error bars, when the runs give them
        e = r.get(key + "_error") if key else None
        return e if isinstance(e, float) else 0.0

    rot = [s for s in ROTATING if by_scenario(rows, s)]
    ng = by_scenario(rows, "Ng")
    colours = n_colours(rows)
    if not rot and not ng:
        return empty_figure(out, title)
    if not rot:  # only Ng: no radius to plot against
        fig, ax = plt.subplots(figsize=(5, 4))
        pts = sorted((r["N"], value(r)) for r in ng if value(r) is not None)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "ks-", label="Ng")
        n_axis(ax, ng)
        ax.set_ylabel(ylabel)
        if hline is not None:
            ax.axhline(hline, color="grey", ls=":", label=hlabel)
        ax.legend(fontsize=8)
        fig.suptitle(title + " (Ng only: against N)")
        fig.tight_layout()
        fig.savefig(out, dpi=110)
        plt.close(fig)
        return
    fig, axes = plt.subplots(1, len(rot), figsize=(5 * len(rot), 4), squeeze=False, sharey=True)
    for c, scen in enumerate(rot):
        ax = axes[0][c]
        sel = by_scenario(rows, scen)
        for n in sorted({r["N"] for r in sel}):
            pts = sorted((r["R_over_h"], value(r), error(r)) for r in sel if r["N"] == n
                         and isinstance(r.get("R_over_h"), float) and value(r) is not None)
            if pts:
                ax.errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=[p[2] for p in pts], fmt="-",
                            marker=MARKERS[scen], color=colours[n], label=f"N = {n:g}", capsize=2)
        for r in ng:
            if value(r) is not None:
                ax.axhline(value(r), color=colours.get(r["N"], "k"), ls="--", lw=0.8)
        if hline is not None:
            ax.axhline(hline, color="grey", ls=":", label=hlabel)
        ax.set_xscale("log")
        ax.set_xlabel("R / h")
        ax.set_title(scen + ("  (dashed: Ng)" if ng else ""), fontsize=10)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel(ylabel)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig08(rows, expo, out):
    title = "Fig. 8: fitted inertial number against N (largest radius)"
    present = [s for s in SCENARIOS if by_scenario(rows, s)]
    if not present:
        return empty_figure(out, title)
    colours = {"Ng": "k", "centrifugal": "tab:blue", "centrifugal+coriolis": "tab:red"}
    fit = fits(expo, "I_fit")
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for scen in present:
        sel = sorted((r for r in at_largest_radius(rows, scen) if r.get("I_fit") is not None), key=lambda r: r["N"])
        if not sel:
            continue
        big = largest_log_r(sel) if scen != "Ng" else None
        label = scen + (f" (log R/H0 = {big:g})" if big is not None else "")
        ax.errorbar([r["N"] for r in sel], [r["I_fit"] for r in sel],
                    yerr=[r.get("I_fit_error") or 0 for r in sel], fmt=MARKERS[scen], color=colours[scen], label=label)
        if scen in fit:
            f = fit[scen]
            ns = [min(r["N"] for r in sel), max(r["N"] for r in sel)]
            ax.plot(ns, [f["prefactor"] * n ** f["exponent"] for n in ns], "-", color=colours[scen],
                    label=f"{scen} fit {fit_label(f)}")
    n_axis(ax, rows)
    ax.set_yscale("log")
    ax.set_ylabel("I_fit")
    ax.legend(fontsize=7)
    ax.set_title("the study: I ~ N^(1/6)", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig09(rows, expo, out):
    title = "Fig. 9: surface velocity against N"
    if not rows:
        return empty_figure(out, title)
    fit = fits(expo, "surface_velocity")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    groups = {}
    for r in rows:
        if r.get("surface_velocity") is None:
            continue
        key = (r["scenario"], None if r["scenario"] == "Ng" else r.get("log_R_over_H0"))
        groups.setdefault(key, []).append(r)
    radii = sorted({k[1] for k in groups if k[1] is not None})
    cmap = plt.get_cmap("plasma")
    colour = {lr: cmap(k / max(len(radii), 1)) for k, lr in enumerate(radii)}
    for (scen, lr), sel in sorted(groups.items(), key=lambda kv: (SCENARIOS.index(kv[0][0]) if kv[0][0] in SCENARIOS else 9, kv[0][1] or 0)):
        sel.sort(key=lambda r: r["N"])
        col = "k" if lr is None else colour[lr]
        ls = STYLES.get(scen, "-")
        label = scen + ("" if lr is None else f", log R/H0 = {lr:g}")
        ax[0].errorbar([r["N"] for r in sel], [r["surface_velocity"] for r in sel], fmt=ls, marker=MARKERS.get(scen, "o"),
                       yerr=[r["surface_velocity_error"] if isinstance(r.get("surface_velocity_error"), float) else 0.0
                             for r in sel], color=col, label=label, ms=4, capsize=2)
        norm = [(r["N"], r["surface_velocity"] / (r["I_fit"] * r["u_star"])) for r in sel
                if r.get("I_fit") and r.get("u_star")]
        if norm:
            ax[1].plot([p[0] for p in norm], [p[1] for p in norm], ls, marker=MARKERS.get(scen, "o"), color=col, ms=4)
    for scen, f in fit.items():
        sel = at_largest_radius(rows, scen)
        ns = [min(r["N"] for r in sel), max(r["N"] for r in sel)]
        ax[0].plot(ns, [f["prefactor"] * n ** f["exponent"] for n in ns], STYLES.get(scen, "-"), color="grey", lw=3,
                   alpha=0.4, label=f"{scen} fit {fit_label(f)}")
    for a in ax:
        n_axis(a, rows)
    ax[0].set_yscale("log")
    ax[0].set_ylabel("u(h) (m/s)")
    ax[0].set_title("the study: u(h) ~ N^(2/3)", fontsize=9)
    ax[0].legend(fontsize=6, ncol=2)
    ax[1].set_ylabel("u(h) / (I u*)")
    ax[1].set_title("normalised (Bagnold: 2 h / (3 d))", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(folder):
    folder = Path(folder)
    rows = read_results(folder)
    expo_path = folder / "exponents.json"
    expo = json.loads(expo_path.read_text()) if expo_path.exists() else {}
    figs = folder / "figures"
    figs.mkdir(exist_ok=True)
    slope = next((r["slope_deg"] for r in rows if isinstance(r.get("slope_deg"), float)), None)
    tan_zeta = math.tan(math.radians(slope)) if slope is not None else None

    def u_over_ustar(r):
        return r["surface_velocity"] / r["u_star"] if r.get("surface_velocity") is not None and r.get("u_star") else None

    jobs = [
        ("fig06_profiles", lambda p: fig06(folder, rows, p)),
        ("fig07_flow_height", lambda p: against_radius(rows, p, "flow_height_d", "h / d", "Fig. 7: flow height against R/h")),
        ("fig08_inertial_number", lambda p: fig08(rows, expo, p)),
        ("fig09_surface_velocity", lambda p: fig09(rows, expo, p)),
        ("fig10_surface_velocity_R", lambda p: against_radius(rows, p, None, "u(h) / u*", "Fig. 10: surface velocity against R/h",
                                                              value=u_over_ustar)),
        ("fig11_basal_force", lambda p: against_radius(rows, p, "basal_force_ratio", "f_b / (m N g)",
                                                       "Fig. 11: basal force against R/h", hline=1.0, hlabel="1")),
        ("fig12_mu_eff", lambda p: against_radius(rows, p, "mu_eff", "mu_eff", "Fig. 12: effective friction against R/h",
                                                  hline=tan_zeta, hlabel=f"tan {slope:g} deg" if slope else None)),
    ]
    failed = 0
    for name, draw in jobs:
        path = figs / (name + ".png")
        try:
            draw(path)
        except Exception:  # one figure's problem must not cost the others
            failed += 1
            print(f"plot_study: {name} failed:", file=sys.stderr)
            traceback.print_exc()
            plt.close("all")
    print(f"plot_study: {len(jobs) - failed} figures in {figs} from {len(rows)} finished cases")
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
