"""The study's figures (its Fig. 3 and 5 to 12, and the Coriolis slow-down) from a sweep folder.

Usage: /usr/bin/python3 tools/plot_study.py SWEEP_DIR
Reads SWEEP_DIR/results.csv, exponents.json and each case's profiles.csv (centridem collect
writes the first two); writes SWEEP_DIR/figures/fig03_theory.png, fig05_snapshot.png, fig06_profiles.png ... fig12_mu_eff.png
and fig13_coriolis_slowdown.png (theory_profiles.csv, also from collect, gives Fig. 3; a case's
state.bin the snapshot).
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep_results import measurement_window, number, read_results  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FormatStrFormatter  # noqa: E402

SCENARIOS = ["Ng", "centrifugal", "centrifugal+coriolis"]
ROTATING = SCENARIOS[1:]
MARKERS = {"Ng": "s", "centrifugal": "o", "centrifugal+coriolis": "^"}
STYLES = {"Ng": "-", "centrifugal": "--", "centrifugal+coriolis": ":"}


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


def plain_log_y(ax):
    """Plain numbers at round values on a log y axis, which matplotlib labels only at powers
    of ten (so a range within one decade gets one label or none)."""
    lo, hi = ax.get_ylim()
    for mantissas in ((1, 1.2, 1.4, 1.6, 1.8, 2, 2.5, 3, 3.5, 4, 5, 6, 7, 8, 9), (1, 2, 3, 4, 5, 6, 8), (1, 2, 5), (1,)):
        ticks = [m * 10.0 ** e for e in range(-4, 5) for m in mantissas if lo <= m * 10.0 ** e <= hi]
        if len(ticks) <= 8:
            break
    if len(ticks) >= 2:
        ax.set_yticks(ticks)
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.yaxis.set_minor_formatter(FormatStrFormatter(""))
    ax.set_ylim(lo, hi)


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


MODEL_STYLES = {"local": (0, (5, 2)), "article": (0, (1, 1.5)), "column": (0, (6, 2, 1, 2))}


def radius_panels(axes, rows, value, error, hline=None, hlabel=None, models=None, expected=None):
    """One axis per rotating scenario present, a line per N; Ng (no radius) as dashed levels.
    models: for centrifugal+coriolis, {model: value(row)} drawn as thin lines per N.
    expected: (column, label) of what a balance predicts, drawn as open markers per N."""
    rot = [s for s in ROTATING if by_scenario(rows, s)]
    ng = by_scenario(rows, "Ng")
    colours = n_colours(rows)
    for c, scen in enumerate(rot):
        ax = axes[c]
        sel = by_scenario(rows, scen)
        for n in sorted({r["N"] for r in sel}):
            at_n = sorted((r for r in sel if r["N"] == n and isinstance(r.get("R_over_h"), float) and value(r) is not None),
                          key=lambda r: r["R_over_h"])
            if at_n:
                ax.errorbar([r["R_over_h"] for r in at_n], [value(r) for r in at_n], yerr=[error(r) for r in at_n],
                            fmt="-", marker=MARKERS[scen], color=colours[n], label=f"N = {n:g}", capsize=2)
            if expected and at_n:
                pts = [(r["R_over_h"], r[expected[0]]) for r in at_n if isinstance(r.get(expected[0]), float)]
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], ls=":", lw=0.8, marker=MARKERS[scen], mfc="none",
                            ms=9, color=colours[n], label=expected[1] if n == min(r["N"] for r in sel) else None)
            for model, predicted in (models or {}).items() if scen == "centrifugal+coriolis" else []:
                pts = [(r["R_over_h"], predicted(r)) for r in at_n if predicted(r) is not None]
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], color=colours[n], lw=0.9, ls=MODEL_STYLES[model],
                            label=f"{model} model" if n == min(r["N"] for r in sel) else None)
        for r in ng:
            if value(r) is not None:
                ax.axhline(value(r), color=colours.get(r["N"], "k"), ls="--", lw=0.8)
        if hline is not None:
            ax.axhline(hline, color="grey", ls=":", label=hlabel)
        ax.set_xscale("log")
        ax.set_xlabel("R / h")
        ax.set_title(scen + ("  (dashed: Ng)" if ng else ""), fontsize=10)
        ax.legend(fontsize=6)
    return rot


def block_error(key):
    def error(r):  # block-average error bars, when the runs give them
        e = r.get(key + "_error") if key else None
        return e if isinstance(e, float) else 0.0
    return error


def against_radius(rows, out, key, ylabel, title, value=None, hline=None, hlabel=None, models=None, second=None,
                   expected=None):
    """Against R/h, one panel per rotating scenario; `second` = (key, ylabel) adds a row below.
    With Ng cases only, against N instead."""
    panels = [(key, ylabel, value or (lambda r: r.get(key)), hline, hlabel, models, expected)]
    if second:
        panels.append((second[0], second[1], lambda r: r.get(second[0]), None, None, None, None))
    rot = [s for s in ROTATING if by_scenario(rows, s)]
    ng = by_scenario(rows, "Ng")
    if not rot and not ng:
        return empty_figure(out, title)
    if not rot:  # only Ng: no radius to plot against
        fig, axes = plt.subplots(len(panels), 1, figsize=(5, 4 * len(panels)), squeeze=False)
        for ax, (k, label, val, hl, hll, _, _) in zip(axes[:, 0], panels):
            pts = sorted((r["N"], val(r)) for r in ng if val(r) is not None)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "ks-", label="Ng")
            n_axis(ax, ng)
            ax.set_ylabel(label)
            if hl is not None:
                ax.axhline(hl, color="grey", ls=":", label=hll)
            ax.legend(fontsize=8)
        fig.suptitle(title + " (Ng only: against N)")
        fig.tight_layout()
        fig.savefig(out, dpi=110)
        plt.close(fig)
        return
    fig, axes = plt.subplots(len(panels), len(rot), figsize=(5 * len(rot), 4 * len(panels)), squeeze=False, sharey="row")
    for row, (k, label, val, hl, hll, mod, exp) in enumerate(panels):
        radius_panels(axes[row], rows, val, block_error(k), hl, hll, mod, exp)
        axes[row][0].set_ylabel(label)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig03(folder, out):
    """The theory's profiles (written by centridem collect from the theory module)."""
    path = folder / "theory_profiles.csv"
    if not path.exists():
        return empty_figure(out, "Fig. 3: theory profiles", "no theory_profiles.csv (run centridem collect)")
    t = read_profiles(path)
    radii = sorted(set(t["R_over_h"]))
    models = ["local", "article", "column"]
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 4.5), sharey=True)
    cmap = plt.get_cmap("plasma")
    for ax, model in zip(axes, models):
        for k, R in enumerate(radii):
            idx = [i for i, r in enumerate(t["R_over_h"]) if r == R]
            ax.plot([t[model][i] for i in idx], [t["y_over_h"][i] for i in idx], color=cmap(k / len(radii)),
                    label=f"R/h = {R:g}")
        idx = [i for i, r in enumerate(t["R_over_h"]) if r == radii[0]]
        ax.plot([t["bagnold"][i] for i in idx], [t["y_over_h"][i] for i in idx], "k--", label="no Coriolis (Bagnold)")
        ax.set_title(f"{model} model", fontsize=10)
        ax.set_xlabel("u / u*")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("y / h")
    with open(path) as f:
        header = f.readline().lstrip("# ").strip()
    fig.suptitle("Fig. 3: Coriolis-corrected profiles of the theory (" + header.replace("u/u* against y/h at ", "") + ")",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def read_state(path):
    """A centridem state or packing file (CDEMPK02): columns x y z vx vy vz wx wy wz radius mass, fixed."""
    import numpy as np
    raw = path.read_bytes()
    if raw[:8] != b"CDEMPK02":
        raise ValueError(f"{path}: not a centridem state file")
    n = int(np.frombuffer(raw[8:16], dtype="<u8")[0])
    cols = np.frombuffer(raw[16:16 + 11 * 8 * n], dtype="<f8").reshape(11, n)
    fixed = np.frombuffer(raw[16 + 88 * n:16 + 89 * n], dtype="u1")
    return cols, fixed


def fig05(folder, rows, out):
    """A flowing sample seen from the side, each particle coloured by its down-slope velocity."""
    from matplotlib.collections import EllipseCollection
    pick = None
    for scen in ["centrifugal+coriolis", "centrifugal", "Ng"]:
        sel = sorted(at_largest_radius(rows, scen), key=lambda r: -r["N"])
        sel = [r for r in sel if (folder / r["case"] / "state.bin").exists()]
        if sel:
            pick = sel[0]
            break
    if pick is None:
        return empty_figure(out, "Fig. 5: a flowing sample", "no finished case with its state.bin")
    cols, fixed = read_state(folder / pick["case"] / "state.bin")
    x, y, z, vx, r = cols[0], cols[1], cols[2], cols[3], cols[9]
    d = 2 * float(r.mean())
    fig, ax = plt.subplots(figsize=(6, 8))
    order = z.argsort()  # the front (large z) drawn last, on top
    flowing = fixed[order] == 0
    xs, ys, rs, us = x[order] / d, y[order] / d, r[order] / d, vx[order]
    coll = EllipseCollection(2 * rs[flowing], 2 * rs[flowing], 0, units="xy", offsets=list(zip(xs[flowing], ys[flowing])),
                             offset_transform=ax.transData, cmap="viridis", edgecolors="none")
    coll.set_array(us[flowing])
    ax.add_collection(coll)
    base = ~flowing
    ax.add_collection(EllipseCollection(2 * rs[base], 2 * rs[base], 0, units="xy", offsets=list(zip(xs[base], ys[base])),
                                        offset_transform=ax.transData, facecolors="0.4", edgecolors="none"))
    ax.set_xlim(xs.min() - 1, xs.max() + 1)
    ax.set_ylim(ys.min() - 1, ys[flowing].max() + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d (down the slope; periodic)")
    ax.set_ylabel("y / d (normal to the base)")
    fig.colorbar(coll, ax=ax, label="u_x (m/s)", shrink=0.7)
    radius = "" if pick["scenario"] == "Ng" else f", log(R/H0) = {pick['log_R_over_H0']:g}"
    fig.suptitle(f"Fig. 5: {pick['case']}: {pick['scenario']}, N = {pick['N']:g}{radius}\n"
                 "final state, seen along z (grey: the rough base)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig13(rows, expo, out):
    """The Coriolis slow-down of the surface against R/h, measured and as the models predict."""
    title = "Coriolis slow-down of the surface against R/h"
    sel = [r for r in by_scenario(rows, "centrifugal+coriolis") if r.get("delta_u_over_u_star") is not None]
    if not sel:
        return empty_figure(out, title, "no centrifugal+coriolis case with its centrifugal pair")
    colours = n_colours(rows)
    decay = {f["N"]: f for f in expo.get("delta_u_decay", [])}
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for n in sorted({r["N"] for r in sel}):
        at_n = sorted((r for r in sel if r["N"] == n), key=lambda r: r["R_over_h"])
        xs = [r["R_over_h"] for r in at_n]
        f = decay.get(n)
        label = f"N = {n:g}" + (f": (R/h)^{f['exponent']:.2f}" + (f" ± {f['error']:.2f}" if f.get("error") else "") if f else "")
        ax[0].errorbar(xs, [r["delta_u_over_u_star"] for r in at_n],
                       yerr=[r.get("delta_u_over_u_star_error") or 0 for r in at_n], fmt="^", color=colours[n],
                       label=label, capsize=2)
        if f:
            ax[0].plot(xs, [f["prefactor"] * x ** f["exponent"] for x in xs], "-", color=colours[n], lw=0.8)
        for model in ["local", "article", "column"]:
            pts = [(r["R_over_h"], r.get("delta_u_over_u_star_" + model)) for r in at_n]
            pts = [p for p in pts if p[1] is not None]
            if pts:
                ax[1].plot([p[0] for p in pts], [p[1] for p in pts], color=colours[n], ls=MODEL_STYLES[model],
                           label=f"{model}" if n == min(r["N"] for r in sel) else None)
    ax[0].set_xscale("log")
    ax[0].set_yscale("log")
    plain_log_y(ax[0])
    ax[0].set_xlabel("R / h")
    ax[0].set_ylabel("Δu / u* = (u(h)[centrifugal] - u(h)[+Coriolis]) / u*")
    ax[0].set_title("measured, with the power-law fit per N (the study: -0.3; constant I: -0.5)", fontsize=8)
    ax[0].legend(fontsize=7)
    ax[1].axhline(0, color="grey", lw=0.5)
    ax[1].set_xscale("log")
    ax[1].set_xlabel("R / h")
    ax[1].set_ylabel("predicted Δu / u* at the centrifugal case's I")
    ax[1].set_title("the three models, at constant I (negative: faster with Coriolis)", fontsize=8)
    ax[1].legend(fontsize=7)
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
    # The study's two statements about its Ng-like cases: I of about 0.08 at N = 1, growing as
    # N^(1/6). Drawn for comparison only; nothing is fitted to it.
    ns = [1.0, 50.0]
    ax.plot(ns, [0.08 * n ** (1 / 6) for n in ns], "--", color="grey", label="the study: about 0.08 N^(1/6)")
    n_axis(ax, rows)
    ax.set_yscale("log")
    plain_log_y(ax)
    ax.set_ylabel("I_fit")
    ax.legend(fontsize=7)
    ax.set_title("the study: I ~ N^(1/6), I about 0.08 at N = 1", fontsize=9)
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
    plain_log_y(ax[0])
    ax[0].set_ylabel("u(h) (m/s)")
    ax[0].set_title("the study: u(h) ~ N^(2/3)", fontsize=9)
    # Fourteen entries: beside the panels rather than over the points.
    fig.legend(*ax[0].get_legend_handles_labels(), fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    ax[1].set_ylabel("u(h) / (I u*)")
    ax[1].set_title("normalised (Bagnold: 2 h / (3 d))", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)


def main(folder):
    folder = Path(folder)
    rows = read_results(folder)
    if len({measurement_window(r) for r in rows}) > 1:
        print(f"{folder}: its cases were measured over several windows; the study's figures draw one value per "
              "case (for the article's protocol: tools/protocol_study.py)", file=sys.stderr)
        return 2
    expo_path = folder / "exponents.json"
    expo = json.loads(expo_path.read_text()) if expo_path.exists() else {}
    figs = folder / "figures"
    figs.mkdir(exist_ok=True)
    slope = next((r["slope_deg"] for r in rows if isinstance(r.get("slope_deg"), float)), None)
    tan_zeta = math.tan(math.radians(slope)) if slope is not None else None

    def u_over_ustar(r):
        return r["surface_velocity"] / r["u_star"] if r.get("surface_velocity") is not None and r.get("u_star") else None

    jobs = [
        ("fig03_theory", lambda p: fig03(folder, p)),
        ("fig05_snapshot", lambda p: fig05(folder, rows, p)),
        ("fig06_profiles", lambda p: fig06(folder, rows, p)),
        ("fig07_flow_height", lambda p: against_radius(rows, p, "flow_height_d", "h / d",
                                                       "Fig. 7: flow height and solid fraction against R/h",
                                                       second=("phi_star", "phi*"))),
        ("fig08_inertial_number", lambda p: fig08(rows, expo, p)),
        ("fig09_surface_velocity", lambda p: fig09(rows, expo, p)),
        ("fig10_surface_velocity_R", lambda p: against_radius(
            rows, p, "surface_velocity", "u(h) / u*", "Fig. 10: surface velocity against R/h (thin: the models at the "
            "centrifugal case's I)", value=u_over_ustar,
            models={m: (lambda r, m=m: r.get("u_surface_over_u_star_" + m)) for m in ["local", "article", "column"]})),
        ("fig11_basal_force", lambda p: against_radius(rows, p, "basal_force_ratio", "f_b / (m N g)",
                                                       "Fig. 11: basal force against R/h (open: the steady momentum "
                                                       "balance)", hline=1.0, hlabel="1",
                                                       expected=("body_force_ratio", "balance"))),
        ("fig12_mu_eff", lambda p: against_radius(rows, p, "mu_eff", "mu_eff", "Fig. 12: effective friction against R/h "
                                                  "(open: the steady momentum balance)", hline=tan_zeta,
                                                  hlabel=f"tan {slope:g} deg" if slope else None,
                                                  expected=("mu_body", "balance"))),
        ("fig13_coriolis_slowdown", lambda p: fig13(rows, expo, p)),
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
